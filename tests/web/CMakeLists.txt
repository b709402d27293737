# Tests of camheadd --http (API, MJPEG stream, the page in headless Chromium).
