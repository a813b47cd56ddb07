"""Files: run files (HDF5), checkpoints, exports."""
