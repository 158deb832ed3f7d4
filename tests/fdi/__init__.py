"""Tests of dpfdi_batch/fdi/: calibration, detection, isolation and what derives from them."""
