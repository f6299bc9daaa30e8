"""Server side of lift's environment bridge (msgs/bridge.proto, docs/bridge.md).

An environment process implements `Environments` and calls `serve(envs)`.
The actor starts it with the socket as fd 3 (LIFT_BRIDGE_FD=3); `--socket
PATH` listens on a Unix socket instead (one actor at a time). Messages are a
4-byte little-endian length, then one serialized protobuf message.

bridge_pb2 is generated from msgs/bridge.proto (the build writes it to
<build>/python/bridge_pb2.py; or `protoc --python_out=DIR -I msgs
msgs/bridge.proto`); put its folder on PYTHONPATH.
"""

import os
import socket
import struct
import sys

import bridge_pb2 as pb

PROTOCOL_VERSION = 1
MAX_MESSAGE_BYTES = 64 << 20


class Environments:
    """K environments. Subclasses fill in the methods below."""

    name = "environment"

    def hello(self, hello):
        """Checks the actor's Hello; returns a bridge_pb2.HelloReply."""
        raise NotImplementedError

    def reset(self, env, setup, world_seed, episode_seed):
        """Starts an episode in env; returns a bridge_pb2.Observation."""
        raise NotImplementedError

    def step(self, env_actions):
        """Steps each (env, action vector) once; returns Observations in order."""
        raise NotImplementedError

    def close(self):
        pass


def add_action_head(space, name, *values):
    """Appends lift head `name` to an ActionSpace: values[i] is what the
    head's value i sets, a list of (component, setting) pairs ([] = nothing)."""
    h = space.heads.add()
    h.lift_head = name
    for assignment in values:
        a = h.values.add()
        for component, setting in assignment:
            a.components.append(component)
            a.settings.append(setting)


def read_exactly(conn, n):
    chunks = []
    while n > 0:
        chunk = conn.recv(n)
        if not chunk:
            return None
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def read_request(conn):
    header = read_exactly(conn, 4)
    if header is None:
        return None
    (n,) = struct.unpack("<I", header)
    if n > MAX_MESSAGE_BYTES:
        raise ValueError("a message length of %d bytes" % n)
    body = read_exactly(conn, n)
    if body is None:
        return None
    request = pb.Request()
    request.ParseFromString(body)
    return request


def write_raw(conn, body):
    conn.sendall(struct.pack("<I", len(body)) + body)


def write_reply(conn, reply):
    write_raw(conn, reply.SerializeToString())


def connections(argv):
    """The socket the actor gave us (fd 3), or, with --socket PATH, every
    connection accepted there in turn (an actor reconnects after a failure)."""
    if "--socket" in argv:
        path = argv[argv.index("--socket") + 1]
        if os.path.exists(path):
            os.unlink(path)
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        server.bind(path)
        server.listen(1)
        while True:
            conn, _ = server.accept()
            yield conn
    fd = os.environ.get("LIFT_BRIDGE_FD")
    if fd is None:
        sys.exit("lift_bridge: no LIFT_BRIDGE_FD and no --socket PATH: run me from lift-actor "
                 "(actor.bridge.command) or give --socket")
    yield socket.socket(fileno=int(fd))


def handle(envs, request):
    """One request -> its Reply (exceptions become Reply.error)."""
    reply = pb.Reply()
    reply.seq = request.seq
    kind = request.WhichOneof("body")
    try:
        if kind == "hello":
            reply.hello.CopyFrom(envs.hello(request.hello))
        elif kind == "reset":
            r = request.reset
            obs = envs.reset(r.env, r.setup, r.world_seed, r.episode_seed)
            reply.observations.observations.append(obs)
        elif kind == "step":
            pairs = [(a.env, list(a.action)) for a in request.step.actions]
            reply.observations.observations.extend(envs.step(pairs))
        elif kind == "close":
            reply.closed.SetInParent()
        else:
            reply.error = "unknown request %r" % kind
    except Exception as e:  # the actor logs it and restarts us
        reply.error = "%s: %s" % (type(e).__name__, e)
    return reply


def serve(envs, argv=None, hooks=None):
    """Answers requests until the actor closes the connection.

    hooks(request, conn) may answer instead (the test environment's faults):
    it returns True when it did.
    """
    try:
        for conn in connections(sys.argv if argv is None else argv):
            with conn:
                while True:
                    try:
                        request = read_request(conn)
                    except (ConnectionError, ValueError):
                        break  # the actor went away or sent garbage: the next connection
                    if request is None:
                        break
                    if hooks is not None and hooks(request, conn):
                        continue
                    write_reply(conn, handle(envs, request))
                    if request.WhichOneof("body") == "close":
                        break
    finally:
        envs.close()


def check_hello(hello, name, num_envs=None, height=None, width=None):
    """A HelloReply with the common checks done; error set when refused."""
    reply = pb.HelloReply()
    reply.protocol_version = PROTOCOL_VERSION
    reply.environment = name
    reply.num_envs = hello.num_envs if num_envs is None else num_envs
    reply.height = hello.height if height is None else height
    reply.width = hello.width if width is None else width
    if hello.protocol_version != PROTOCOL_VERSION:
        reply.error = "protocol version %d, this environment speaks %d" % (
            hello.protocol_version, PROTOCOL_VERSION)
    return reply
