"""meshcat's server on 127.0.0.1 only: a script, run as a child by ``LoopbackServer``.

Why this module exists: meshcat (0.3.2) can be told the host of its ZMQ socket
(``ZMQWebSocketBridge(host=...)``, ``127.0.0.1`` by default) but not of its web server: the
bridge starts that with ``self.app.listen(port)``, so tornado listens on every interface,
and neither the bridge's constructor nor ``meshcat-server``'s options (``--zmq-url``,
``--open``, TLS files, ngrok) set the address. The whole adapter is :class:`LoopbackBridge`,
which overrides the bridge's public ``make_app`` (the method that builds the web
application) to pass the bridge's own host to ``listen``. Nothing private is used.

Like ``meshcat-server``, it prints ``zmq_url=...`` and ``web_url=...`` on its own lines,
then serves; it stops on SIGINT or SIGTERM, and when its stdin reaches end of file, so it
does not outlive a parent (:class:`ffdock.viz.live.LoopbackServer`) that closes it or dies.
Nothing imports this module: it runs only as that child (``python -P <this file>``), and
needs meshcat only.
"""

from __future__ import annotations

import functools
import os
import sys
import threading

HOST = "127.0.0.1"


def _exit_at_end_of_stdin() -> None:
    sys.stdin.buffer.read()  # returns at end of file: the parent closed it, or died
    os._exit(0)


def main() -> None:
    """Serve until stdin closes or the process is interrupted."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge with its web server, like its ZMQ socket, on ``host`` only."""

        def make_app(self):
            app = super().make_app()
            app.listen = functools.partial(app.listen, address=self.host)
            return app

    threading.Thread(target=_exit_at_end_of_stdin, daemon=True).start()
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
