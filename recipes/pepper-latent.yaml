# Pepper with the paper's latent-to-latent policy on phase-1 models that cover real motion and the
# arm workspace (recipes/_latent.yaml).
name: pepper-latent
description: Pepper (14 joints, NAO's joint names; the paper drove it with NAO's policy), the paper's latent-to-latent policy on a robot VAE that covers the arm workspace and a skeleton VAE trained on real and synthetic motion; budget=paper unless budget= is given
base: _latent
robot: pepper
