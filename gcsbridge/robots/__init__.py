"""Robot models (URDF + collision spheres) shipped as package data, and batched forward kinematics."""
