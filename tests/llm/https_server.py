#!/usr/bin/env python3
"""A one-shot HTTPS chat-completions server on 127.0.0.1 for the llm tests.

Answers each POST with the next reply of --replies (a JSON list of {"status", "body"}), records
each request body as one JSON line in --requests, writes its port to --port-file once listening,
and exits after --lifetime seconds or when the replies are used up.
"""
import argparse
import http.server
import json
import ssl
import threading


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cert", required=True)
    ap.add_argument("--key", required=True)
    ap.add_argument("--replies", required=True)
    ap.add_argument("--requests", required=True)
    ap.add_argument("--port-file", required=True)
    ap.add_argument("--lifetime", type=float, default=20)
    args = ap.parse_args()
    with open(args.replies) as f:
        replies = json.load(f)
    served = []

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_POST(self):
            body = self.rfile.read(int(self.headers.get("Content-Length", "0")))
            with open(args.requests, "a") as out:
                out.write(json.dumps({"path": self.path, "body": body.decode()}) + "\n")
            reply = replies[min(len(served), len(replies) - 1)]
            served.append(1)
            data = reply["body"].encode()
            self.send_response(reply["status"])
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)
            if len(served) >= len(replies):
                threading.Thread(target=server.shutdown, daemon=True).start()

        def log_message(self, *a):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(args.cert, args.key)
    server.socket = context.wrap_socket(server.socket, server_side=True)
    threading.Timer(args.lifetime, lambda: threading.Thread(target=server.shutdown).start()).start()
    with open(args.port_file + ".tmp", "w") as f:
        f.write(str(server.server_address[1]))
    import os
    os.replace(args.port_file + ".tmp", args.port_file)
    server.serve_forever()
    os._exit(0)


if __name__ == "__main__":
    main()
