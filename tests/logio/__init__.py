"""Tests of dpfdi_batch/logio/: log I/O."""
