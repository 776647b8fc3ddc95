#!/usr/bin/env python3
"""A deterministic stand-in for an OpenAI-compatible chat-completions server,
for llm_cli_test.sh: POST /v1/chat/completions answered from the prompt's
text (labeller, zones, search, instructions, judge), on 127.0.0.1.

  fake_openai_server.py PORT_FILE COUNT_FILE

Writes the port it listens on to PORT_FILE, and the number of requests
answered so far to COUNT_FILE after each request. Runs until killed.
"""
import json
import re
import sys
from http.server import BaseHTTPRequestHandler, HTTPServer

COUNT = 0


def user_text(body):
    text = ""
    for m in body["messages"]:
        if m["role"] != "user":
            continue
        c = m["content"]
        if isinstance(c, str):
            text = c
        else:
            text = "".join(p.get("text", "") for p in c if p["type"] == "text")
    return text


def answer(body):
    text = user_text(body)
    if "mosaic of" in text:
        n = int(re.search(r"\((\d+) crops\)", text).group(1))
        cells = [{"cell": i, "is_product": True,
                  "name": "Fake Masala %d" % (i % 4), "brand": "Fake",
                  "packaging": "box", "category": "Spices",
                  "blurry": i % 5 == 4} for i in range(n)]
        return {"cells": cells}
    if "Store zones" in text:
        return {"zone": "spices"}
    if "Criterion:" in text:
        return {"score": 4, "reason": "fake judge"}
    if "The shopper asks" in text:
        first = text.split("one per line:\n")[1].split("\n")[0]
        return {"intent": "product", "dish": "", "ingredients": [],
                "exact": [{"name": first, "reason": "fake choice"}],
                "alternative": [], "related": []}
    if '"instructions"' in text:
        return {"instructions": "Walk straight ahead for about 5 meters, "
                                "then turn left. The target is on your left."}
    return {"error": "unknown prompt"}


class Handler(BaseHTTPRequestHandler):
    def do_POST(self):
        global COUNT
        length = int(self.headers.get("Content-Length", "0"))
        body = json.loads(self.rfile.read(length))
        content = json.dumps(answer(body))
        reply = json.dumps({"choices": [{"index": 0, "message": {
            "role": "assistant", "content": content}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(reply)))
        self.end_headers()
        self.wfile.write(reply)
        COUNT += 1
        with open(sys.argv[2], "w") as f:
            f.write(str(COUNT))

    def log_message(self, *args):
        pass


def main():
    server = HTTPServer(("127.0.0.1", 0), Handler)
    with open(sys.argv[2], "w") as f:
        f.write("0")
    with open(sys.argv[1], "w") as f:
        f.write(str(server.server_address[1]))
    server.serve_forever()


if __name__ == "__main__":
    main()
