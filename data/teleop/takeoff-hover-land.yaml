# A first flight for fpr-teleop --script (format fpr-teleop-script/1,
# docs/formats.md): arm, climb at 0.2 m/s for 3 s, hover, close the legs a
# little and open them again, descend, land. Times in seconds from the
# start of fpr-teleop; each step's inputs hold until the next changes them.
format: fpr-teleop-script/1
steps:
  - {t: 5.0, action: arm}
  - {t: 8.0, v_H: [0, 0, 0.2]}
  - {t: 11.0, v_H: [0, 0, 0]}
  - {t: 15.0, legs_deg: [45, 45, 45]}
  - {t: 20.0, legs_deg: [50, 50, 50]}
  - {t: 25.0, v_H: [0, 0, -0.15]}
  - {t: 28.0, action: land}
  - {t: 40.0, action: end}
