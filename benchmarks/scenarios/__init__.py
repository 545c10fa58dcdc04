"""Benchmark scenarios, installed as package data (fri_mpc.scenarios): one TOML file per scenario."""
