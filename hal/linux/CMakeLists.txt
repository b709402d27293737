# Linux backends
