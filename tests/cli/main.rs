//! End-to-end tests of the `pgrad` binary and library, in one test binary (each file directly
//! under tests/ would link all of Burn again).

mod common;
mod evaluate;
mod exit_codes;
mod golden;
mod hostile;
mod killed;
mod library;
mod readme;
mod reliability;
mod render;
mod report;
mod reproduce;
mod sweep;
mod tensorboard;
mod train;
mod vectorise;
mod verify_env;
