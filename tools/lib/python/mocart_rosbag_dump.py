#!/usr/bin/env python3
"""Dump the topics mocart-import needs from a ROS 1 bag as plain text lines (mocart-import parses them).

Run by `mocart-import BAG ...` with the project's .venv python (rosbags 0.11.9, scripts/requirements.txt); the
conversion into a mocart session is C++ (io/src/import_bag.cpp, unit-tested). One line per record, numbers
with 17 significant digits, times in integer nanoseconds (bag receive time, then header.stamp):

  T <topic> <type> <count>                      every connection of the bag (all topics, imported or not)
  I <recv_ns> <stamp_ns> <seq> <wx> <wy> <wz>   sensor_msgs/Imu angular_velocity, rad/s, in the IMU's frame
  O <recv_ns> <stamp_ns> <seq> <x> <y> <qx> <qy> <qz> <qw> <vx> <wz>
                                                nav_msgs/Odometry pose (m, quaternion) and twist (m/s, rad/s)
  F <recv_ns> <stamp_ns> <seq> <status> <lat_deg> <lon_deg> <alt_m> <cov_east_m2>
                                                sensor_msgs/NavSatFix (status -1 = no fix)
  E <topic> <reason>                            a message that did not deserialise (counted, skipped)
  D <messages read>                             the end (a dump without it was cut short)
Exit 2 with a message on stderr when the bag cannot be read or a topic has an unexpected type.
"""
import argparse
import sys

EXPECTED = {"imu": "sensor_msgs/msg/Imu", "odom": "nav_msgs/msg/Odometry", "fix": "sensor_msgs/msg/NavSatFix"}


def stamp_ns(h):
    return h.stamp.sec * 1000000000 + h.stamp.nanosec


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--imu", default="/imu/data")
    ap.add_argument("--odom", default="/husky_velocity_controller/odom")
    ap.add_argument("--fix", default="/fix")
    a = ap.parse_args()
    try:
        from rosbags.rosbag1 import Reader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as e:
        print(f"mocart_rosbag_dump: the rosbags library is not installed in this python ({sys.executable}): {e}; "
              "scripts/requirements.txt pins rosbags 0.11.9 (scripts/setup.sh)", file=sys.stderr)
        return 2
    store = get_typestore(Stores.ROS1_NOETIC)
    roles = {a.imu: "imu", a.odom: "odom", a.fix: "fix"}
    out = sys.stdout
    try:
        with Reader(a.bag) as r:
            for c in r.connections:
                out.write(f"T {c.topic} {c.msgtype} {c.msgcount}\n")
                role = roles.get(c.topic)
                if role and c.msgtype != EXPECTED[role]:
                    print(f"{a.bag}: topic {c.topic} is {c.msgtype}, expected {EXPECTED[role]}", file=sys.stderr)
                    return 2
            wanted = [c for c in r.connections if c.topic in roles]
            n = 0
            for c, t, raw in r.messages(connections=wanted):
                n += 1
                try:
                    m = store.deserialize_ros1(raw, c.msgtype)
                except Exception as e:  # noqa: BLE001 (any decoding failure is counted by the importer)
                    out.write(f"E {c.topic} {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}\n")
                    continue
                role = roles[c.topic]
                h = m.header
                if role == "imu":
                    w = m.angular_velocity
                    vals = (w.x, w.y, w.z)
                elif role == "odom":
                    p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
                    vals = (p.x, p.y, q.x, q.y, q.z, q.w, v.linear.x, v.angular.z)
                else:
                    vals = (m.status.status, m.latitude, m.longitude, m.altitude, m.position_covariance[0])
                numbers = " ".join(repr(float(x)) for x in vals)
                out.write(f"{role[0].upper()} {t} {stamp_ns(h)} {h.seq} {numbers}\n")
            out.write(f"D {n}\n")
    except Exception as e:  # noqa: BLE001
        print(f"{a.bag}: not a readable ROS 1 bag: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
