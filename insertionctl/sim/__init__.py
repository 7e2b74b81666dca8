"""The PyBullet cell: UR5e, gripper, wrist cameras, F/T sensor, board and socket. The only
package that imports pybullet."""
