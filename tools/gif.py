"""Minimal animated GIF writer (stdlib + numpy) for the demo's preview animation.

Colours are quantized to a fixed 8×8×4 RGB palette (256 entries): plenty for fire, which lives on the
dark-red-to-yellow ramp.
"""

import struct

import numpy as np


def _palette():
    r, g, b = np.meshgrid(np.arange(8), np.arange(8), np.arange(4), indexing="ij")
    rgb = np.stack([r * 255 // 7, g * 255 // 7, b * 255 // 3], axis=-1).reshape(-1, 3)
    return rgb.astype(np.uint8)


def _indices(frame):
    img = np.asarray(frame)
    if img.dtype != np.uint8:
        img = (np.clip(img, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
    img = img[:, :, :3].astype(np.int32)
    r = (img[:, :, 0] * 7 + 127) // 255
    g = (img[:, :, 1] * 7 + 127) // 255
    b = (img[:, :, 2] * 3 + 127) // 255
    return (r * 32 + g * 4 + b).astype(np.uint8)


def _lzw(indices, min_code_size=8):
    """GIF's variable-width LZW, emitting a clear code whenever the table fills."""
    clear, end = 1 << min_code_size, (1 << min_code_size) + 1
    table = {bytes([i]): i for i in range(clear)}
    next_code, width = end + 1, min_code_size + 1
    out, bit_buffer, bit_count = bytearray(), 0, 0

    def emit(code):
        nonlocal bit_buffer, bit_count
        bit_buffer |= code << bit_count
        bit_count += width
        while bit_count >= 8:
            out.append(bit_buffer & 0xFF)
            bit_buffer >>= 8
            bit_count -= 8

    emit(clear)
    data = indices.tobytes()
    prefix = data[:1]
    for i in range(1, len(data)):
        candidate = prefix + data[i:i + 1]
        if candidate in table:
            prefix = candidate
            continue
        emit(table[prefix])
        if next_code < 4096:
            table[candidate] = next_code
            if next_code == (1 << width) and width < 12:
                width += 1
            next_code += 1
        else:
            emit(clear)
            table = {bytes([j]): j for j in range(clear)}
            next_code, width = end + 1, min_code_size + 1
        prefix = data[i:i + 1]
    emit(table[prefix])
    emit(end)
    if bit_count:
        out.append(bit_buffer & 0xFF)
    return bytes(out)


def write_gif(path, frames, fps=12):
    """Write (H, W, 3) float [0, 1] or uint8 frames (row 0 at the top) as a looping GIF."""
    frames = list(frames)
    h, w = np.asarray(frames[0]).shape[:2]
    delay = max(int(round(100 / fps)), 2)
    with open(path, "wb") as f:
        f.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0xF7, 0, 0))   # global colour table of 256
        f.write(_palette().tobytes())
        f.write(b"\x21\xFF\x0BNETSCAPE2.0\x03\x01\x00\x00\x00")      # loop forever
        for frame in frames:
            f.write(struct.pack("<BBBBHBB", 0x21, 0xF9, 4, 0, delay, 0, 0))
            f.write(struct.pack("<BHHHHB", 0x2C, 0, 0, w, h, 0))
            data = _lzw(_indices(frame))
            f.write(b"\x08")
            for i in range(0, len(data), 255):
                block = data[i:i + 255]
                f.write(bytes([len(block)]) + block)
            f.write(b"\x00")
        f.write(b"\x3B")
