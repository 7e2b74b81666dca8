"""Data collection: General Backward Learning (Algorithm 1) into an HDF5 dataset."""
