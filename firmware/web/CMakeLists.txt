# camhead_web: the HTTP server and page of camheadd --http.
