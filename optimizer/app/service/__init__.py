"""dynmanip's redundancy-resolution service (the application layer).

An HTTP and WebSocket API on FastAPI, started by ``dynmanip serve``, and a Python
:class:`~service.client.Client`.
"""

from .client import Client, RemoteResolver

__all__ = ["Client", "RemoteResolver"]
