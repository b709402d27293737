# camhead_pictures: text, legends, charts and annotated maps drawn into images (see include/).
