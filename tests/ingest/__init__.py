"""Tests of dpfdi_batch/ingest/: ingest and logger shapes."""
