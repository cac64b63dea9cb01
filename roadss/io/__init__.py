"""Data in and out: the sensor schema and observation sets, data loggers' files and channel maps."""
