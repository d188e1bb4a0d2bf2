// mocart encoder board: reads two quadrature wheel encoders, latches both counts in one timer interrupt and
// streams them in the mocart encoder protocol (docs/encoder_protocol.md) over USB serial.
// Board: Teensy 4.0/4.1 (Teensyduino, Encoder library) or any Arduino with interrupt-capable pins.
// Wiring: left encoder A/B on pins 2/3, right encoder A/B on pins 4/5, common ground, 5 V encoder supply
// through level shifters on 3.3 V boards. Rate: 100 Hz (LATCH_HZ). Baud: 115200 on a hardware UART;
// USB serial ignores the baud.
#include <Encoder.h>

static const uint32_t LATCH_HZ = 100;
static const uint8_t SYNC0 = 0xA5, SYNC1 = 0x5A, TYPE_COUNTS = 1, COUNTS_LEN = 17;
static const uint8_t FLAG_LEFT_FAULT = 1, FLAG_RIGHT_FAULT = 2, FLAG_RESET = 4;

Encoder left_enc(2, 3);
Encoder right_enc(4, 5);
IntervalTimer latch_timer;

volatile bool latched = false;
volatile int32_t latched_left = 0, latched_right = 0;
volatile uint32_t latched_time_us = 0;
uint32_t seq = 0;
uint8_t flags = FLAG_RESET;  // the first frame after boot says so: the driver keeps its counts continuous

// Both counts and the time are taken in the same interrupt: one instant for both wheels.
void latch() {
  latched_left = left_enc.read();
  latched_right = right_enc.read();
  latched_time_us = micros();
  latched = true;
}

// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over type..flags.
uint16_t crc16(const uint8_t* p, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= (uint16_t)p[i] << 8;
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1;
  }
  return crc;
}

void put32(uint8_t* p, uint32_t v) {
  p[0] = v; p[1] = v >> 8; p[2] = v >> 16; p[3] = v >> 24;  // little-endian
}

void setup() {
  Serial.begin(115200);
  latch_timer.begin(latch, 1000000 / LATCH_HZ);
}

void loop() {
  if (!latched) return;
  noInterrupts();
  const int32_t l = latched_left, r = latched_right;
  const uint32_t t = latched_time_us;
  latched = false;
  interrupts();
  uint8_t f[23];
  f[0] = SYNC0; f[1] = SYNC1; f[2] = TYPE_COUNTS; f[3] = COUNTS_LEN;
  put32(f + 4, seq++);
  put32(f + 8, t);
  put32(f + 12, (uint32_t)l);
  put32(f + 16, (uint32_t)r);
  f[20] = flags;
  const uint16_t crc = crc16(f + 2, 19);
  f[21] = crc & 0xFF; f[22] = crc >> 8;
  Serial.write(f, sizeof f);
  flags = 0;
}
