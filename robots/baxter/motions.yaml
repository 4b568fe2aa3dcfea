# Keyframe reference motions for Baxter (docs/robots.md). Each keyframe is a commanded target (joints
# left out take the rest value), reached by linear interpolation over `move` seconds and held
# for `hold` seconds; every class starts from rest. Angles in degrees, Baxter SDK signs
# (mirror of a left pose: negate s0, e0, w0, w2; keep s1, e1, w1).
units: deg
rest: {left_s0: 50, left_s1: 58, left_e0: -43, left_e1: 54, left_w0: 20, left_w1: 30, left_w2: 10,
       right_s0: -50, right_s1: 58, right_e0: 43, right_e1: 54, right_w0: -20, right_w1: 30, right_w2: -10}
classes:
  cheer_up:          # both arms thrown up, three times
    - {q: {left_s0: 5, left_s1: -78, left_e0: 0, left_e1: 5, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: -5, right_s1: -78, right_e0: 0, right_e1: 5, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.9, hold: 0.2}
    - {q: {left_s0: 20, left_s1: -25, left_e0: 0, left_e1: 75, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: -20, right_s1: -25, right_e0: 0, right_e1: 75, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.6, hold: 0.0}
    - {q: {left_s0: 5, left_s1: -78, left_e0: 0, left_e1: 5, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: -5, right_s1: -78, right_e0: 0, right_e1: 5, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.6, hold: 0.2}
    - {q: {left_s0: 20, left_s1: -25, left_e0: 0, left_e1: 75, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: -20, right_s1: -25, right_e0: 0, right_e1: 75, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.6, hold: 0.0}
    - {q: {left_s0: 5, left_s1: -78, left_e0: 0, left_e1: 5, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: -5, right_s1: -78, right_e0: 0, right_e1: 5, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.6, hold: 0.3}
  hand_waving:       # right upper arm out to the side, forearm up, swinging side to side
    - {q: {right_s0: -24, right_s1: -1, right_e0: 160, right_e1: 95, right_w0: 0, right_w1: 0, right_w2: 0}, move: 1.0, hold: 0.1}
    - {q: {right_s0: -22, right_s1: 1, right_e0: 170, right_e1: 55, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.4, hold: 0.0}
    - {q: {right_s0: -24, right_s1: -1, right_e0: 160, right_e1: 95, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.4, hold: 0.0}
    - {q: {right_s0: -22, right_s1: 1, right_e0: 170, right_e1: 55, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.4, hold: 0.0}
    - {q: {right_s0: -24, right_s1: -1, right_e0: 160, right_e1: 95, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.4, hold: 0.2}
  pointing:          # right arm stretched forward, then a little to the right
    - {q: {right_s0: 17, right_s1: -4, right_e0: 89, right_e1: 18, right_w0: 0, right_w1: 0, right_w2: 0}, move: 1.0, hold: 1.0}
    - {q: {right_s0: -10, right_s1: -6, right_e0: 89, right_e1: 18, right_w0: 0, right_w1: 0, right_w2: 0}, move: 0.6, hold: 0.8}
  wipe_face:         # right gripper in front of the head screen, rubbing up and down
    - {q: {right_s0: 5, right_s1: -11, right_e0: 113, right_e1: 103, right_w0: 32, right_w1: 69, right_w2: 0}, move: 1.0, hold: 0.1}
    - {q: {right_s0: 2, right_s1: -3, right_e0: 108, right_e1: 108, right_w0: 24, right_w1: 76, right_w2: 0}, move: 0.5, hold: 0.0}
    - {q: {right_s0: 5, right_s1: -11, right_e0: 113, right_e1: 103, right_w0: 32, right_w1: 69, right_w2: 0}, move: 0.5, hold: 0.0}
    - {q: {right_s0: 2, right_s1: -3, right_e0: 108, right_e1: 108, right_w0: 24, right_w1: 76, right_w2: 0}, move: 0.5, hold: 0.0}
    - {q: {right_s0: 5, right_s1: -11, right_e0: 113, right_e1: 103, right_w0: 32, right_w1: 69, right_w2: 0}, move: 0.5, hold: 0.3}
  salute:            # right gripper raised to the top of the head screen, held
    - {q: {right_s0: -17, right_s1: -33, right_e0: 146, right_e1: 113, right_w0: 0, right_w1: 0, right_w2: 0}, move: 1.2, hold: 1.4}
  palms_together:    # both grippers meet in front of the chest, held
    - {q: {left_s0: -13, left_s1: 40, left_e0: -109, left_e1: 104, left_w0: 0, left_w1: 0, left_w2: 0,
           right_s0: 13, right_s1: 40, right_e0: 109, right_e1: 104, right_w0: 0, right_w1: 0, right_w2: 0}, move: 1.2, hold: 1.6}
