"""Tests of dpfdi_batch/report/: the outputs."""
