"""Writing small glTF 2.0 files for the tests, straight from the specification's
JSON layout (no glTF library: the files are an independent check of the reader).

>>> g = Gltf()
>>> mesh = g.mesh([g.primitive(positions, normals=..., uvs=..., indices=..., material=g.material(...))])
>>> g.node(mesh=mesh, translation=(1, 0, 0))
>>> g.save(path)                                  # .gltf (embedded buffers) or .glb
"""

from __future__ import annotations

import base64
import io
import json
import struct
from pathlib import Path

import numpy as np
from PIL import Image

FLOAT, UINT = 5126, 5125
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}


class Gltf:
    def __init__(self):
        self.doc = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": [], "meshes": [],
                    "materials": [], "nodes": [], "scenes": [{"nodes": []}], "scene": 0}
        self.blob = bytearray()

    def _view(self, data: bytes) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)})
        self.blob += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, integer: bool = False) -> int:
        a = np.asarray(values, np.uint32 if integer else np.float32)
        a2 = a.reshape(len(a), -1)
        entry = {"bufferView": self._view(a2.tobytes()), "componentType": UINT if integer else FLOAT,
                 "count": len(a2), "type": TYPES[a2.shape[1]]}
        if not integer:
            entry["min"], entry["max"] = a2.min(axis=0).tolist(), a2.max(axis=0).tolist()
        self.doc["accessors"].append(entry)
        return len(self.doc["accessors"]) - 1

    def image(self, pixels) -> int:
        """An RGB(A) uint8 image (top row first), embedded as PNG in the buffer."""
        out = io.BytesIO()
        Image.fromarray(np.asarray(pixels, np.uint8)).save(out, format="PNG")
        self.doc.setdefault("images", []).append({"bufferView": self._view(out.getvalue()), "mimeType": "image/png"})
        return len(self.doc["images"]) - 1

    def texture(self, pixels, sampler: dict | None = None) -> int:
        entry = {"source": self.image(pixels)}
        if sampler is not None:
            self.doc.setdefault("samplers", []).append(sampler)
            entry["sampler"] = len(self.doc["samplers"]) - 1
        self.doc.setdefault("textures", []).append(entry)
        return len(self.doc["textures"]) - 1

    def material(self, **m) -> int:
        """``base_color``, ``metallic``, ``roughness``, ``base_color_texture`` (index),
        and any glTF material key (``normalTexture``, ``alphaMode``, ...) as is."""
        pbr = {}
        for ours, theirs in (("base_color", "baseColorFactor"), ("metallic", "metallicFactor"),
                             ("roughness", "roughnessFactor")):
            if ours in m:
                pbr[theirs] = m.pop(ours)
        if "base_color_texture" in m:
            pbr["baseColorTexture"] = {"index": m.pop("base_color_texture")}
        self.doc["materials"].append({"pbrMetallicRoughness": pbr, **m})
        return len(self.doc["materials"]) - 1

    def primitive(self, positions, normals=None, uvs=None, indices=None, material=None, tangents=None) -> dict:
        attributes = {"POSITION": self.accessor(positions)}
        if normals is not None:
            attributes["NORMAL"] = self.accessor(normals)
        if uvs is not None:
            attributes["TEXCOORD_0"] = self.accessor(uvs)
        if tangents is not None:
            attributes["TANGENT"] = self.accessor(tangents)
        p = {"attributes": attributes}
        if indices is not None:
            p["indices"] = self.accessor(np.asarray(indices).reshape(-1), integer=True)
        if material is not None:
            p["material"] = material
        return p

    def mesh(self, primitives, name: str | None = None) -> int:
        self.doc["meshes"].append({"primitives": primitives, **({"name": name} if name else {})})
        return len(self.doc["meshes"]) - 1

    def node(self, root: bool = True, **n) -> int:
        self.doc["nodes"].append({k: (list(v) if isinstance(v, tuple) else v) for k, v in n.items()})
        index = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(index)
        return index

    def save(self, path) -> Path:
        path = Path(path)
        doc = json.loads(json.dumps(self.doc))
        doc = {k: v for k, v in doc.items() if v != []}
        blob = bytes(self.blob)
        if path.suffix == ".glb":
            doc["buffers"] = [{"byteLength": len(blob)}]
            text = json.dumps(doc).encode()
            text += b" " * (-len(text) % 4)
            blob += b"\0" * (-len(blob) % 4)
            body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(blob), b"BIN\0") + blob
            path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
        else:
            doc["buffers"] = [{"byteLength": len(blob),
                               "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]
            path.write_text(json.dumps(doc))
        return path


def quad(size: float = 1.0):
    """A square of side 2*size in the z = 0 plane facing +z: positions, normals,
    glTF texture coordinates ((0, 0) at the top-left, so the image is upright),
    indices."""
    s = size
    positions = [[-s, -s, 0], [s, -s, 0], [s, s, 0], [-s, s, 0]]
    normals = [[0, 0, 1]] * 4
    uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
    return positions, normals, uvs, [0, 1, 2, 0, 2, 3]
