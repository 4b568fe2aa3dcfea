# Keyframe reference motions for Pepper (docs/robots.md). Each keyframe is a commanded target (joints
# left out take the rest value), reached by linear interpolation over `move` seconds and held
# for `hold` seconds; every class starts from rest. Angles in degrees, NAOqi signs. The hand
# opening is a plain number in [0.02, 0.98] and is written here in the same units as the rest,
# so 28.65 "degrees" is an opening of 0.5.
units: deg
rest: {LShoulderPitch: 80, RShoulderPitch: 80, LShoulderRoll: 10, RShoulderRoll: -10,
       LElbowYaw: -45, RElbowYaw: 45, LElbowRoll: -25, RElbowRoll: 25, LHand: 28.65, RHand: 28.65}
classes:
  cheer_up:          # both arms thrown up, three times
    - {q: {LShoulderPitch: -75, RShoulderPitch: -75, LShoulderRoll: 20, RShoulderRoll: -20, LElbowRoll: -5, RElbowRoll: 5}, move: 0.6, hold: 0.2}
    - {q: {LShoulderPitch: -25, RShoulderPitch: -25, LShoulderRoll: 30, RShoulderRoll: -30, LElbowRoll: -50, RElbowRoll: 50}, move: 0.4, hold: 0.0}
    - {q: {LShoulderPitch: -80, RShoulderPitch: -80, LShoulderRoll: 15, RShoulderRoll: -15, LElbowRoll: -5, RElbowRoll: 5}, move: 0.4, hold: 0.2}
    - {q: {LShoulderPitch: -25, RShoulderPitch: -25, LShoulderRoll: 30, RShoulderRoll: -30, LElbowRoll: -50, RElbowRoll: 50}, move: 0.4, hold: 0.0}
    - {q: {LShoulderPitch: -75, RShoulderPitch: -75, LShoulderRoll: 20, RShoulderRoll: -20, LElbowRoll: -5, RElbowRoll: 5}, move: 0.4, hold: 0.4}
  hand_waving:       # right upper arm out to the side, forearm up, swinging side to side
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 80, RHand: 50}, move: 0.8, hold: 0.1}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 35, RHand: 50}, move: 0.35, hold: 0.0}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 80, RHand: 50}, move: 0.35, hold: 0.0}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 35, RHand: 50}, move: 0.35, hold: 0.0}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 80, RHand: 50}, move: 0.35, hold: 0.0}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -70, RElbowYaw: 90, RElbowRoll: 35, RHand: 50}, move: 0.35, hold: 0.2}
  pointing:          # right arm straight forward, then a little to the right
    - {q: {RShoulderPitch: -5, RShoulderRoll: -3, RElbowYaw: 0, RElbowRoll: 1, RHand: 2}, move: 0.8, hold: 1.0}
    - {q: {RShoulderPitch: -10, RShoulderRoll: -30, RElbowYaw: 0, RElbowRoll: 1, RHand: 2}, move: 0.5, hold: 0.8}
  wipe_face:         # right hand in front of the face, rubbing up and down / sideways
    - {q: {RShoulderPitch: -27, RShoulderRoll: -1, RElbowYaw: 19, RElbowRoll: 50}, move: 0.8, hold: 0.1}
    - {q: {RShoulderPitch: -12, RShoulderRoll: -12, RElbowYaw: 34, RElbowRoll: 66}, move: 0.4, hold: 0.0}
    - {q: {RShoulderPitch: -27, RShoulderRoll: -1, RElbowYaw: 19, RElbowRoll: 50}, move: 0.4, hold: 0.0}
    - {q: {RShoulderPitch: -12, RShoulderRoll: -12, RElbowYaw: 34, RElbowRoll: 66}, move: 0.4, hold: 0.0}
    - {q: {RShoulderPitch: -27, RShoulderRoll: -1, RElbowYaw: 19, RElbowRoll: 50}, move: 0.4, hold: 0.3}
  salute:            # right hand raised to the forehead, held
    - {q: {RShoulderPitch: -59, RShoulderRoll: -23, RElbowYaw: 3, RElbowRoll: 73, RHand: 50}, move: 0.9, hold: 1.4}
  palms_together:    # both hands meet in front of the chest, held
    - {q: {LShoulderPitch: 10, LShoulderRoll: 1, LElbowYaw: -31, LElbowRoll: -47,
           RShoulderPitch: 10, RShoulderRoll: -1, RElbowYaw: 31, RElbowRoll: 47, LHand: 50, RHand: 50}, move: 0.9, hold: 1.6}
