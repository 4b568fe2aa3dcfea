# Keyframe reference motions for C-3PO (docs/robots.md). Each keyframe is a commanded target (joints
# left out take the rest value), reached by linear interpolation over `move` seconds and held
# for `hold` seconds; every class starts from rest. Angles in degrees. Mirror of a right pose:
# keep ShoulderRoll, ElbowYaw, WristYaw, WristPitch; negate ShoulderPitch and ElbowRoll.
units: deg
rest: {LShoulderPitch: -45, RShoulderPitch: 45, LElbowRoll: -10, RElbowRoll: 10}
classes:
  cheer_up:          # both arms thrown up, three times
    - {q: {LShoulderRoll: 1, LShoulderPitch: 111, LElbowYaw: -63, LElbowRoll: -7, RShoulderRoll: 1, RShoulderPitch: -111, RElbowYaw: -63, RElbowRoll: 7}, move: 0.7, hold: 0.2}
    - {q: {LShoulderPitch: 46, LElbowYaw: -47, LElbowRoll: -80, RShoulderPitch: -46, RElbowYaw: -47, RElbowRoll: 80}, move: 0.5, hold: 0.0}
    - {q: {LShoulderRoll: 1, LShoulderPitch: 111, LElbowYaw: -63, LElbowRoll: -7, RShoulderRoll: 1, RShoulderPitch: -111, RElbowYaw: -63, RElbowRoll: 7}, move: 0.5, hold: 0.2}
    - {q: {LShoulderPitch: 46, LElbowYaw: -47, LElbowRoll: -80, RShoulderPitch: -46, RElbowYaw: -47, RElbowRoll: 80}, move: 0.5, hold: 0.0}
    - {q: {LShoulderRoll: 1, LShoulderPitch: 111, LElbowYaw: -63, LElbowRoll: -7, RShoulderRoll: 1, RShoulderPitch: -111, RElbowYaw: -63, RElbowRoll: 7}, move: 0.5, hold: 0.4}
  hand_waving:       # right upper arm out to the side, forearm up, swinging side to side
    - {q: {RShoulderRoll: -3, RShoulderPitch: -39, RElbowYaw: -79, RElbowRoll: 85}, move: 0.8, hold: 0.1}
    - {q: {RShoulderRoll: 3, RShoulderPitch: -40, RElbowYaw: -84, RElbowRoll: 42}, move: 0.35, hold: 0.0}
    - {q: {RShoulderRoll: -3, RShoulderPitch: -39, RElbowYaw: -79, RElbowRoll: 85}, move: 0.35, hold: 0.0}
    - {q: {RShoulderRoll: 3, RShoulderPitch: -40, RElbowYaw: -84, RElbowRoll: 42}, move: 0.35, hold: 0.0}
    - {q: {RShoulderRoll: -3, RShoulderPitch: -39, RElbowYaw: -79, RElbowRoll: 85}, move: 0.35, hold: 0.0}
    - {q: {RShoulderRoll: 3, RShoulderPitch: -40, RElbowYaw: -84, RElbowRoll: 42}, move: 0.35, hold: 0.2}
  pointing:          # right arm stretched forward, then a little to the right
    - {q: {RShoulderRoll: -89, RShoulderPitch: 48, RElbowYaw: -2, RElbowRoll: 0}, move: 0.8, hold: 1.0}
    - {q: {RShoulderRoll: -89, RShoulderPitch: 24, RElbowYaw: 4, RElbowRoll: 1}, move: 0.5, hold: 0.8}
  wipe_face:         # right hand in front of the face, rubbing up and down
    - {q: {RShoulderRoll: -92, RShoulderPitch: 40, RElbowYaw: 44, RElbowRoll: 113}, move: 0.8, hold: 0.1}
    - {q: {RShoulderRoll: -73, RShoulderPitch: 32, RElbowYaw: 40, RElbowRoll: 127}, move: 0.4, hold: 0.0}
    - {q: {RShoulderRoll: -92, RShoulderPitch: 40, RElbowYaw: 44, RElbowRoll: 113}, move: 0.4, hold: 0.0}
    - {q: {RShoulderRoll: -73, RShoulderPitch: 32, RElbowYaw: 40, RElbowRoll: 127}, move: 0.4, hold: 0.0}
    - {q: {RShoulderRoll: -92, RShoulderPitch: 40, RElbowYaw: 44, RElbowRoll: 113}, move: 0.4, hold: 0.3}
  salute:            # right hand raised to the forehead, held
    - {q: {RShoulderRoll: 19, RShoulderPitch: -83, RElbowYaw: -86, RElbowRoll: 104}, move: 0.9, hold: 1.4}
  palms_together:    # both hands meet in front of the chest, held
    - {q: {LShoulderRoll: -31, LShoulderPitch: -39, LElbowYaw: 42, LElbowRoll: -95,
           RShoulderRoll: -31, RShoulderPitch: 39, RElbowYaw: 42, RElbowRoll: 95}, move: 0.9, hold: 1.6}
