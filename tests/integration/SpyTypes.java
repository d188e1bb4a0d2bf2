// Decodes every event of an LCM log with the classes lcm-spy would find on the CLASSPATH.
import java.util.Map;
import java.util.TreeMap;

public class SpyTypes {
  public static void main(String[] args) throws Exception {
    lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
    lcm.logging.Log log = new lcm.logging.Log(args[0], "r");
    Map<String, Integer> counts = new TreeMap<>();
    int undecoded = 0;
    while (true) {
      lcm.logging.Log.Event ev;
      try {
        ev = log.readNext();
      } catch (java.io.EOFException e) {
        break;
      }
      long fp = new java.io.DataInputStream(new java.io.ByteArrayInputStream(ev.data)).readLong();
      Class<?> cls = db.getClassByFingerprint(fp);
      if (cls == null) {
        undecoded++;
        continue;
      }
      cls.getConstructor(byte[].class).newInstance(ev.data);
      counts.merge(ev.channel + " " + cls.getName(), 1, Integer::sum);
    }
    for (Map.Entry<String, Integer> e : counts.entrySet()) System.out.println(e.getKey() + " " + e.getValue());
    System.out.println("undecoded " + undecoded);
  }
}
