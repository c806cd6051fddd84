"""MITL semantics, timed automata, workspace partition and WTS, product search."""
