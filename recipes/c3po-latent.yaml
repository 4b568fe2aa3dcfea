# C-3PO with the paper's latent-to-latent policy on phase-1 models that cover real motion and the
# arm workspace (recipes/_latent.yaml).
name: c3po-latent
description: C-3PO droid (14 joints), the paper's latent-to-latent policy on a robot VAE that covers the arm workspace and a skeleton VAE trained on real and synthetic motion; budget=paper unless budget= is given
base: _latent
robot: c3po
