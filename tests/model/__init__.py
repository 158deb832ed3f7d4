"""Tests of dpfdi_batch/model/: the model and its wind fit."""
