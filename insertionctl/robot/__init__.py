"""Robot interface and Pinocchio kinematics; a real UR5e backend can implement `Robot` too."""
