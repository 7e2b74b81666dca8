"""Learned residual policy: ResNet18 backbone, batch-shared augmentations, multi-objective network."""
