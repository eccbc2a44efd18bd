"""OS-level isolation of the sandbox worker: the bootstrap, the hardening layers, the pipe protocol, the
worker loop and the host-side client (:class:`~.client.WorkerController`)."""
