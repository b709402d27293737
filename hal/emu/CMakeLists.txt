# emulated backends
