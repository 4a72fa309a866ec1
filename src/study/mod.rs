//! Studies: study files, runner, indicators, outputs and pictures.
