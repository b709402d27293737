# bsp
