#!/usr/bin/env python3
"""Validates JSON documents against a JSON Schema 2020-12 (python3-jsonschema).

usage: validate-json.py SCHEMA DOC.json [DOC.json ...]
       validate-json.py SCHEMA --manifest manifest.json   (every entry's "provenance")
Schemas that $ref a sibling file (transfer-config.schema.json) are resolved from the
schema's folder. Exit 0 when every document validates, 1 otherwise (errors on stderr).
"""
import json
import pathlib
import sys

import jsonschema
from jsonschema import Draft202012Validator


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    schema_path = pathlib.Path(argv[1]).resolve()
    schema = json.loads(schema_path.read_text())
    store = {}
    for sibling in schema_path.parent.glob("*.schema.json"):
        doc = json.loads(sibling.read_text())
        store[sibling.name] = doc
        if "$id" in doc:
            store[doc["$id"]] = doc
    resolver = jsonschema.RefResolver(base_uri=schema.get("$id", schema_path.as_uri()), referrer=schema, store=store)
    validator = Draft202012Validator(schema, resolver=resolver)
    docs = []
    if argv[2] == "--manifest":
        manifest = json.loads(pathlib.Path(argv[3]).read_text())
        for entry in manifest["clips"]:
            if entry.get("provenance") is not None:
                docs.append((entry["path"], entry["provenance"]))
    else:
        for p in argv[2:]:
            docs.append((p, json.loads(pathlib.Path(p).read_text())))
    bad = 0
    for name, doc in docs:
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
        for e in errors:
            print(f"{name}: {'/'.join(map(str, e.path)) or '(root)'}: {e.message}", file=sys.stderr)
        bad += bool(errors)
    print(f"validated {len(docs)} documents, {bad} invalid")
    return 1 if bad or not docs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
