"""Tests of dpfdi_batch/simulator/: the simulator."""
