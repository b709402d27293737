# Tests of camhead_pictures.
