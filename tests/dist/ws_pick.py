#!/usr/bin/env python3
"""A bare WebSocket viewer for the ranks' tests (the standard library has no WebSocket client):
opens ws://127.0.0.1:PORT/ws, says hello, sets a viewport and a camera, waits for a frame, then
picks each point given and prints the server's pick answers as one JSON array.

  ws_pick.py PORT WIDTH HEIGHT CAMERA_JSON X,Y [X,Y ...]

With WS_PICK_STILL set to a path, it then highlights the first two particles the picks hit and
writes the payload of the next still (the image file) there.
"""

import base64
import json
import os
import socket
import struct
import sys


def send_text(sock, text):
    data = text.encode()
    mask = os.urandom(4)
    head = bytes([0x81])
    n = len(data)
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + struct.pack(">H", n)
    else:
        head += bytes([0x80 | 127]) + struct.pack(">Q", n)
    sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))


def recv_exact(sock, n):
    out = b""
    while len(out) < n:
        chunk = sock.recv(n - len(out))
        if not chunk:
            raise SystemExit("the server closed the socket")
        out += chunk
    return out


def recv_frame(sock):
    b0, b1 = recv_exact(sock, 2)
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack(">H", recv_exact(sock, 2))[0]
    elif n == 127:
        n = struct.unpack(">Q", recv_exact(sock, 8))[0]
    return b0 & 0x0F, recv_exact(sock, n)


def main():
    port, width, height, camera = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), json.loads(sys.argv[4])
    points = [tuple(float(v) for v in p.split(",")) for p in sys.argv[5:]]
    sock = socket.create_connection(("127.0.0.1", port), timeout=60)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        reply += sock.recv(4096)
    if b" 101 " not in reply.split(b"\r\n", 1)[0]:
        raise SystemExit("no upgrade: " + reply.decode(errors="replace"))
    send_text(sock, json.dumps({"type": "hello", "client": "ws_pick"}))
    send_text(sock, json.dumps({"type": "viewport", "width": width, "height": height, "dpr": 1}))
    send_text(sock, json.dumps(dict(camera, type="camera", seq=1)))
    # A frame first: a pick answers what the view shows.
    while True:
        op, payload = recv_frame(sock)
        if op == 2:
            first = struct.unpack_from("<Q", payload, 8)[0]
            break
    # One at a time: a session may have at most 4 picks waiting.
    answers = {}
    for seq, (x, y) in enumerate(points):
        send_text(sock, json.dumps({"type": "pick", "x": x, "y": y, "seq": seq}))
        while seq not in answers:
            op, payload = recv_frame(sock)
            if op == 1:
                message = json.loads(payload)
                if message.get("type") == "pick":
                    answers[message["seq"]] = message
                elif message.get("type") == "error":
                    raise SystemExit("error: " + payload.decode())
    still = os.environ.get("WS_PICK_STILL")
    if still:
        ids = [a["id"] for a in (answers[k] for k in sorted(answers)) if a.get("hit")][:2]
        send_text(sock, json.dumps({"type": "settings", "highlight": ids}))
        send_text(sock, json.dumps(dict(camera, type="camera", seq=2)))
        # The header (48 bytes): the frame id at 8, the camera seq at 16, the kind (1: still) at
        # 33. Every frame acknowledged: the server sends the next only then.
        send_text(sock, json.dumps({"type": "ack", "frame": first}))
        while True:
            op, payload = recv_frame(sock)
            if op == 2:
                send_text(sock, json.dumps({"type": "ack", "frame": struct.unpack_from("<Q", payload, 8)[0]}))
                if struct.unpack_from("<Q", payload, 16)[0] == 2 and payload[33] == 1:
                    open(still, "wb").write(payload[48:])
                    break
            if op == 1 and json.loads(payload).get("type") == "error":
                raise SystemExit("error: " + payload.decode())
    print(json.dumps([answers[k] for k in sorted(answers)]))


if __name__ == "__main__":
    main()
