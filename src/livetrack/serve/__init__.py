"""The live web dashboard (``livetrack serve``): cameras, their pipelines and a web server.

- :mod:`livetrack.serve.camera`: one camera's pipeline in a thread, changed live;
- :mod:`livetrack.serve.site`: the cameras of one server and their deployment file;
- :mod:`livetrack.serve.frames`: JPEG frames shared by the viewers;
- :mod:`livetrack.serve.security`: token, same-origin and file-path guards;
- :mod:`livetrack.serve.app`: the FastAPI application (page, WebSocket, MJPEG, REST);
- :mod:`livetrack.serve.runner`: uvicorn in a thread (tests, benchmarks) or in front.

The wire format and the routes are described in ``docs/dashboard.md``.
"""
