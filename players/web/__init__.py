"""A face in any browser: a page (``index.html``, ``face.js``, written here, nothing fetched) that draws
the cartoon on a 2-D canvas and the Waters head with WebGL from frames sent over a WebSocket.

The faces' geometry stays in Python: the cartoon's shapes (:meth:`players.cartoon.CartoonPlayer.shapes`)
and the Waters head's deformed meshes (:meth:`players.waters.WatersPlayer.pose`) are computed here per
frame and sent as numbers (:mod:`players.web.wire`); the page only rasterises them.
:class:`players.web.server.FaceServer` serves the page and the frames.
"""
