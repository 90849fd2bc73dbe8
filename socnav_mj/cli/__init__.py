"""Command-line entry points; each catches SocNavError and exits 2 with one line."""
