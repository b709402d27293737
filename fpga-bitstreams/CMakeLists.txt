# register maps
