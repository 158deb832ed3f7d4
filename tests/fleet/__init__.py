"""Tests of dpfdi_batch/fleet/: fleet nights."""
