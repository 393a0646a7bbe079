"""The belt kernel's two arrays, seen from Python: packing its blocks, growing them, views of one.

The layout (block ids, slots, widths) is ``kernel.py``'s; this module only allocates it: an int64
array that starts with the header, (start, length) per block, followed by the int blocks, and a
float64 array of the float blocks (``kernel.py`` says why two arrays). The per-contact blocks
have ``capacity`` rows; the anchors in them (the deflections carried from one substep to the
next) survive a growth.
"""

from __future__ import annotations

import numpy as np

from crawler_gym.robot.belt import kernel as k

# the blocks with a row per contact (``capacity`` rows): their row widths
_PER_CONTACT = {
    k.I_KEYS: 2 * 3,  # both halves
    k.I_ON_EDGE: 1,
    k.I_TAKEN: 1,
    k.I_PENDING: 1,
    k.F_CONTACTS: k.CONTACT_WIDTH,
    k.F_ANCHORS: 2 * k.ANCHOR_WIDTH,
    k.F_PENDING_FORCES: k.PENDING_WIDTH,
}


class Workspace:
    """``ints`` and ``floats``, the arrays ``kernel.belt_substep`` takes, and views of their blocks."""

    def __init__(self, blocks: dict[int, np.ndarray], capacity: int) -> None:
        """``blocks``: the content of every block that is not per-contact, by block id."""
        missing = set(range(k.N_BLOCKS)) - set(_PER_CONTACT) - set(blocks)
        if missing:
            raise ValueError(f"kernel blocks {sorted(missing)} have no content")
        self.ints, self.floats = _pack(blocks, capacity)

    def block(self, block: int) -> np.ndarray:
        """A view of one block (flat)."""
        start, length = self.ints[2 * block], self.ints[2 * block + 1]
        return (self.ints if block < k.F_PARAMS else self.floats)[start : start + length]

    @property
    def scalars(self) -> np.ndarray:
        return self.block(k.I_SCALARS)

    @property
    def params(self) -> np.ndarray:
        return self.block(k.F_PARAMS)

    def repack(self, replaced: dict[int, np.ndarray], capacity: int = 0) -> None:
        """New arrays with the ``replaced`` blocks and room for ``capacity`` contacts (at least the
        present room), keeping every other block and the anchors."""
        old = int(self.scalars[k.S_CAPACITY])
        capacity = max(old, capacity)
        kept = {b: self.block(b).copy() for b in range(k.N_BLOCKS) if b not in _PER_CONTACT and b not in replaced}
        keys = self.block(k.I_KEYS).reshape((2, old, 3)).copy()
        anchors = self.block(k.F_ANCHORS).reshape((2, old, k.ANCHOR_WIDTH)).copy()
        self.ints, self.floats = _pack(kept | replaced, capacity)
        self.block(k.I_KEYS).reshape((2, capacity, 3))[:, :old] = keys
        self.block(k.F_ANCHORS).reshape((2, capacity, k.ANCHOR_WIDTH))[:, :old] = anchors


def _pack(blocks: dict[int, np.ndarray], capacity: int) -> tuple[np.ndarray, np.ndarray]:
    sized = {b: np.zeros(capacity * width) for b, width in _PER_CONTACT.items()} | blocks
    header = 2 * k.N_BLOCKS
    int_ids, float_ids = range(k.F_PARAMS), range(k.F_PARAMS, k.N_BLOCKS)  # int blocks first
    ints = np.zeros(header + sum(sized[b].size for b in int_ids), dtype=np.int64)
    floats = np.zeros(sum(sized[b].size for b in float_ids))
    for ids, out, start in ((int_ids, ints, header), (float_ids, floats, 0)):
        for b in ids:
            data = np.ravel(sized[b])
            ints[2 * b], ints[2 * b + 1] = start, data.size
            out[start : start + data.size] = data
            start += data.size
    ints[ints[2 * k.I_SCALARS] + k.S_CAPACITY] = capacity
    return ints, floats
