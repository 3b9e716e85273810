"""Reads a recording and tables written by activenem with generic tools only
(Python `mcap` with the protobuf decoder, `pyarrow`) and prints what it saw as
JSON, for tests/tests/interop.rs to compare with what was written."""
import json
import sys

import pyarrow.parquet as pq
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main(mcap_path, table_paths):
    out = {"topics": {}, "frames": [], "metadata": {}, "tables": {}}
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out["profile"] = reader.get_header().profile
        for m in reader.iter_metadata():
            out["metadata"][m.name] = dict(m.metadata)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out["topics"].setdefault(channel.topic, 0)
            out["topics"][channel.topic] += 1
            if channel.topic == "/frame":
                out["frames"].append({
                    "t": decoded.t, "step": decoded.step, "x_o": decoded.x_o,
                    "d11": list(decoded.d11), "d12": list(decoded.d12),
                    "log_time": message.log_time,
                })
            if channel.topic == "/mesh/topology":
                out["n_nodes"] = decoded.n_nodes
                out["n_elements_entries"] = len(decoded.elements)
            if channel.topic == "/object":
                out.setdefault("force_active_x", []).append(decoded.force_active_x)
    for p in table_paths:
        t = pq.read_table(p)
        meta = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items()
                if not k.startswith(b"ARROW")}
        out["tables"][p] = {"columns": t.to_pydict(), "metadata": meta}
    json.dump(out, sys.stdout, allow_nan=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
