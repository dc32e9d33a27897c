"""A client's rclpy plumbing: its own context and node, spun in a background thread.

Every callback notifies one condition variable, and :meth:`Session.wait_for` re-checks a
predicate on each notification (and at least every 50 ms): waits are on conditions, never
sleeps. Service calls use ``call_async`` with a timeout; rclpy's signal handlers are not
installed (Ctrl-C is a plain KeyboardInterrupt in the caller), and the domain and discovery
range are rclpy's own: ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE as every ROS tool
reads them.
"""
from __future__ import annotations

import contextlib
import os
import threading
import time

from jumper_actuation.commander.errors import CommandTimeout


class Session:
    """One rclpy context, node and single-threaded executor (module doc)."""

    def __init__(self, name: str | None = None, namespace: str = 'jumper'):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        try:
            self.node = Node(name or f'commander_{os.getpid()}', namespace=namespace,
                             context=self.context)
        except BaseException:
            rclpy.try_shutdown(context=self.context)
            raise
        # one thread: every callback runs in _spin, so once it has returned none is left
        # to fail on the destroyed node
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.cond = threading.Condition()
        self._clients: dict = {}
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        with contextlib.suppress(Exception):      # the context is shutting down
            self.executor.spin()

    def notify(self):
        with self.cond:
            self.cond.notify_all()

    def wait_for(self, predicate, timeout: float, what: str = 'condition'):
        """Block until ``predicate()`` is truthy and return it; CommandTimeout naming
        ``what`` after ``timeout`` s. Exceptions of the predicate pass through."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                value = predicate()
                if value:
                    return value
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CommandTimeout(f'timed out after {timeout:g} s waiting for {what}')
                self.cond.wait(min(left, 0.05))

    def subscribe(self, msg_type, topic: str, callback, qos):
        """A subscription whose callback (under the condition's lock) notifies waiters."""
        def cb(msg):
            with self.cond:
                callback(msg)
                self.cond.notify_all()
        return self.node.create_subscription(msg_type, topic, cb, qos)

    def client(self, srv_type, name: str):
        client = self._clients.get(name)
        if client is None:
            client = self.node.create_client(srv_type, name)
            self._clients[name] = client
        return client

    def service_ready(self, srv_type, name: str, timeout: float) -> bool:
        return self.client(srv_type, name).wait_for_service(timeout_sec=timeout)

    def call(self, srv_type, name: str, request=None, timeout: float = 5.0,
             resend_after: float | None = None, answered=None):
        """Call a service; its response, or ``answered()``'s value (evidence elsewhere that
        the request was served) when no response came within ``resend_after`` s.
        CommandTimeout when the service is not there or no answer came within ``timeout``
        s.

        ``resend_after`` (s): send the request again when nothing answered by then. A loaded
        machine can match the service's response writer to this client's reader after the
        request arrived; the server then drops the response ("failed to send response
        (timeout): client will not receive response", rmw_fastrtps) and the call would wait
        forever. Only for requests that may be repeated (or with ``answered`` saying when
        a first one was served)."""
        client = self.client(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise CommandTimeout(f'service {name} not available after {timeout:g} s')
        req = request if request is not None else srv_type.Request()
        first = time.monotonic()
        deadline = first + timeout
        futures = []
        patience = resend_after if resend_after is not None else timeout

        def done():
            got = next((f for f in futures if f.done()), None)
            if got is not None:
                return got
            # the evidence stands in for a response that has not come in its own time
            if answered is not None and time.monotonic() - first >= patience:
                return answered()
            return None

        while True:
            futures.append(client.call_async(req))
            futures[-1].add_done_callback(lambda _f: self.notify())
            left = deadline - time.monotonic()
            wait = left if resend_after is None else min(left, resend_after)
            try:
                got = self.wait_for(done, max(wait, 0.0), f'the response of {name}')
            except CommandTimeout:
                if time.monotonic() >= deadline:
                    raise CommandTimeout(f'timed out after {timeout:g} s waiting for the '
                                         f'response of {name} ({len(futures)} sent)') from None
                continue
            return got.result() if got in futures else got

    def close(self):
        """Stop spinning first, then destroy: a node destroyed under a spinning executor
        leaves tasks that fail with 'destruction was requested'."""
        with contextlib.suppress(Exception):      # shutting down anyway
            self.executor.shutdown(timeout_sec=2.0)
        self._thread.join(timeout=5.0)
        with contextlib.suppress(Exception):      # shutting down anyway
            self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
