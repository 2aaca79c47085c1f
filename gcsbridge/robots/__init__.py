"""Robot models (URDF + collision spheres) shipped as package data, and batched forward kinematics."""

from .model import CollisionPrimitive, RobotModel, as_pose, load_robot, robot_data_path, robot_names

__all__ = ["CollisionPrimitive", "RobotModel", "as_pose", "load_robot", "robot_data_path", "robot_names"]
