"""Each row's noise stream: the Philox key a reset draws, the step counter the transition advances and
the row's noise scale (:class:`NoiseStreams`, around :class:`~actuator_env.physics.kernel.NoiseStream`).

The noise itself is drawn inside the compiled transition (:func:`actuator_env.physics.kernel.standard_normals`);
this module only keys and scales the streams, in Python, at a reset.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from actuator_env.physics import kernel
from actuator_env.physics.dynamics import NoiseParams

# Keys of the rows' noise streams are drawn below this bound (Philox4x32's key words are 32 bits).
KEY_BOUND = 2**32


class NoiseStreams:
    """Each row's noise stream (:class:`~actuator_env.physics.kernel.NoiseStream`): a Philox key drawn
    from the row's generator at a reset, the episode's step counter the transition advances, and the
    row's noise scale.

    The transition draws a step's heading and drift from the key and the counter inside the compiled
    row, so no noise is drawn ahead in Python and a row's noise does not depend on the batch it is in.
    With a ``noise_range`` every episode also draws its level (a factor on ``noise``) uniformly from
    the range, after its key.

    Args:
        noise: The noise at level 1 when ``noise_range`` is given, else every episode's noise.
        dt: Step length [time] (the drift's standard deviation depends on it).
        batch: Number of rows ``B``.
        noise_range: ``(low, high)`` levels, or ``None`` (every episode at ``noise``).
    """

    def __init__(
        self, noise: NoiseParams, dt: float, batch: int, noise_range: tuple[float, float] | None = None
    ) -> None:
        self.noise = noise
        self.dt = dt
        self.noise_range = noise_range
        self.levels = np.ones(batch)  # (B,) each row's level, a factor on ``noise``
        scale = np.array([noise.heading_std, math.sqrt(noise.diffusion / dt)], dtype=np.float64)
        self.stream = kernel.NoiseStream(
            key=np.zeros((batch, 2), dtype=np.uint64),
            counter=np.zeros(batch, dtype=np.int64),
            scale=np.tile(scale, (batch, 1)),
        )

    def seed(self, rows: list[int], generators: Sequence[np.random.Generator | None]) -> None:
        """Start each of ``rows``' streams for a new episode: a key from its generator (zeros for
        ``None``: a state set up before any reset), counter 0. One draw of two words, whatever the
        noise level, so a reset seed gives the same scenario and the same standard normals at every
        level; with a ``noise_range``, then one uniform draw for the episode's level (the range's low
        end for ``None``). The arrays are written once for all rows."""
        stream = self.stream
        keys = []
        for row, rng in zip(rows, generators, strict=True):  # each generator's draws in their order
            keys.append((0, 0) if rng is None else draw_key(rng))
            if self.noise_range is not None:
                low, high = self.noise_range
                level = low if rng is None else float(rng.uniform(low, high))
                self.levels[row] = level
                # The arithmetic of NoiseParams.scaled, so a range (L, L) keys the same scale as noise=L.
                scale = stream.scale[row]
                scale[0] = self.noise.heading_std * level
                scale[1] = math.sqrt(self.noise.diffusion * level**2 / self.dt)
        stream.key[rows] = keys
        stream.counter[rows] = 0


def draw_key(rng: np.random.Generator) -> tuple[int, int]:
    """Two words in ``[0, KEY_BOUND)`` from ``rng``: the values, and the generator's state after
    them, of ``rng.integers(0, KEY_BOUND, size=2, dtype=np.uint64)``, in a tenth of its time.

    NumPy draws a full 32-bit range with one ``next_uint32`` of the bit generator per value (its
    bounded-integer path for a range of exactly 2**32, any bit generator); calling that function
    directly skips ``integers``' argument handling, which cost ~30 us of a reset's ~35 (2026-12-17).
    Tested equal to ``integers`` for NumPy's bit generators, also with a half-used 32-bit buffer.
    """
    bits = rng.bit_generator.ctypes
    return bits.next_uint32(bits.state), bits.next_uint32(bits.state)
