"""Fuzzing: any corruption of a valid graph file loads cleanly or fails cleanly."""

from __future__ import annotations

import json
import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fileformat import sample_graph

from nodegraph_morph import fileformat
from nodegraph_morph.errors import GraphFileError
from nodegraph_morph.graph import Graph

VALID = fileformat.dumps(sample_graph())
DOC = json.loads(VALID)
ARRAY_SPANS = [m.span(1) for m in re.finditer(r'"zlib": "([^"]+)"', VALID)]
BASE64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="


def outcome(text: str | bytes) -> str:
    """'ok' or 'error'; anything else (another exception) fails the test."""
    try:
        graph = fileformat.loads(text)
    except GraphFileError as exc:
        assert str(exc)  # a message, never empty
        return "error"
    assert isinstance(graph, Graph)
    fileformat.dumps(graph)  # whatever loads can be saved again
    return "ok"


def json_paths(value, prefix=()):
    """Every (path tuple) into a JSON document, containers included."""
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from json_paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from json_paths(v, (*prefix, i))


PATHS = [p for p in json_paths(DOC) if p]
JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=False),
    st.text(max_size=12), st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def replace_at(doc, path, value):
    doc = json.loads(json.dumps(doc))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


def delete_at(doc, path):
    doc = json.loads(json.dumps(doc))
    target = doc
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return doc


FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(st.integers(0, len(VALID) - 1))
def test_truncated_files(cut):
    expected = "ok" if VALID[:cut].strip() == VALID.strip() else "error"
    assert outcome(VALID[:cut]) == expected


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(VALID.encode()) - 1), st.integers(1, 255)),
                min_size=1, max_size=4))
def test_flipped_bytes_anywhere(flips):
    data = bytearray(VALID.encode())
    for pos, xor in flips:
        data[pos] ^= xor
    outcome(bytes(data))


@FUZZ
@given(st.sampled_from(ARRAY_SPANS), st.data())
def test_flipped_characters_in_encoded_arrays(span, data):
    start, end = span
    pos = data.draw(st.integers(start, end - 1))
    char = data.draw(st.sampled_from(BASE64.replace(VALID[pos], "")))
    text = VALID[:pos] + char + VALID[pos + 1:]
    if outcome(text) == "ok":
        # Only the unused padding bits of the last base64 quantum changed: same data.
        assert fileformat.dumps(fileformat.loads(text)) == VALID


@FUZZ
@given(st.sampled_from(PATHS), JUNK)
def test_values_of_the_wrong_type(path, junk):
    outcome(json.dumps(replace_at(DOC, path, junk)))


@FUZZ
@given(st.sampled_from(PATHS))
def test_missing_keys_and_items(path):
    outcome(json.dumps(delete_at(DOC, path)))
