"""Robot policies. Import submodules directly: the torch-based ones stay unloaded
unless asked for, so the simulator layers never pull in torch."""
