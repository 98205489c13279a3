"""Registration of the TOF camera to the colour camera.

The sensor head's cameras are calibrated together: a TOF pixel's world
point, moved into the colour camera's optical frame and projected, lands on
the colour pixel that saw the same surface. That is how colour reaches TOF
pixels (hue and saturation for the table model) and how an object found in
the point cloud gets its pixels in the colour image (colour and texture
features).

Surprises: the colour image is ~3.6 times finer than the TOF image, so the
projected points of an object are a sparse lattice in the colour image;
:meth:`Registration.color_mask` closes the lattice with a kernel sized to
the TOF pixel footprint. The colour camera sits 3 cm beside the TOF camera,
so near silhouettes a few colour pixels see background the TOF did not:
masks are eroded by ``margin`` pixels to keep features off the background.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.camera import Intrinsics, bounding_box, project, transform
from perception.cloud import Cloud


@dataclass
class Registration:
    """Where each TOF pixel lands in the colour image."""

    intrinsics: Intrinsics    # of the colour camera
    color_pose: np.ndarray    # 4x4 colour optical frame -> world
    uv: np.ndarray            # (h, w, 2) float colour pixel coordinates; NaN if not seen
    visible: np.ndarray       # (h, w) bool: valid TOF pixel inside the colour image
    footprint: float          # colour pixels per TOF pixel (median, along one axis)

    @classmethod
    def between(cls, cloud: Cloud, color_intrinsics, color_pose: np.ndarray) -> "Registration":
        intr = Intrinsics.of(color_intrinsics)
        color_pose = np.asarray(color_pose, dtype=np.float64)
        to_color = np.linalg.inv(color_pose)
        pts = transform(to_color, cloud.world)
        uv, inside = project(pts, intr)
        visible = cloud.valid & inside
        uv = np.where(visible[..., None], uv, np.nan).astype(np.float32)
        with np.errstate(invalid="ignore"):
            z_ratio = np.nanmedian(np.where(visible, cloud.camera[..., 2] / pts[..., 2], np.nan)) \
                if visible.any() else 1.0
        footprint = float(intr.fx / cloud.intrinsics.fx * z_ratio)
        return cls(intr, color_pose, uv, visible, footprint)

    def pixels(self, mask: np.ndarray | None = None,
               box: tuple[int, int, int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Integer colour pixel (rows, cols) of the visible TOF pixels inside ``mask``.

        ``box`` (x0, y0, x1, y1), if given, holds all of ``mask``: only it is
        read, which gives the same pixels in the same order as the whole image.
        """
        visible, uv = self.visible, self.uv
        if box is not None:
            x0, y0, x1, y1 = box
            visible, uv = visible[y0:y1, x0:x1], uv[y0:y1, x0:x1]
            mask = None if mask is None else mask[y0:y1, x0:x1]
        sel = visible if mask is None else (visible & mask)
        uv = uv[sel]
        cols = np.clip(np.rint(uv[:, 0]).astype(np.int32), 0, self.intrinsics.width - 1)
        rows = np.clip(np.rint(uv[:, 1]).astype(np.int32), 0, self.intrinsics.height - 1)
        return rows, cols

    def sample(self, image: np.ndarray, blur: int = 0) -> np.ndarray:
        """Colour-image values at every TOF pixel, shape (h, w, ...); zeros where not visible.

        ``blur`` (odd kernel width, colour pixels) averages over the TOF pixel's
        footprint first, so a TOF pixel sees its whole patch, not one colour pixel.
        """
        self.intrinsics.check(image, "colour image")
        src = cv2.blur(image, (blur, blur)) if blur > 1 else image
        rows, cols = self.pixels()
        out = np.zeros(self.visible.shape + image.shape[2:], dtype=image.dtype)
        out[self.visible] = src[rows, cols]
        return out

    def color_mask(self, tof_mask: np.ndarray, margin: int = 1,
                   box: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """The colour-image mask (H, W bool) covered by the TOF pixels of ``tof_mask``
        (``box``: its bounding box, if known, as for :meth:`pixels`)."""
        return self.color_region(tof_mask, margin, box)[0]

    def color_region(self, tof_mask: np.ndarray, margin: int = 1,
                     box: tuple[int, int, int, int] | None = None
                     ) -> tuple[np.ndarray, tuple[int, int, int, int] | None]:
        """:meth:`color_mask` and its bounding box (None if empty), the box found within the
        window the mask was drawn in: a scan of the whole colour image costs as much as the mask."""
        h, w = self.intrinsics.height, self.intrinsics.width
        mask = np.zeros((h, w), bool)
        rows, cols = self.pixels(tof_mask, box)
        if rows.size == 0:
            return mask, None
        r0, r1 = rows.min(), rows.max()
        c0, c1 = cols.min(), cols.max()
        k = max(3, 2 * int(np.ceil(self.footprint)) + 1)
        pad = k + margin + 1
        y0, x0 = max(0, r0 - pad), max(0, c0 - pad)
        y1, x1 = min(h, r1 + pad + 1), min(w, c1 + pad + 1)
        crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
        crop[rows - y0, cols - x0] = 1
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
        crop = cv2.morphologyEx(crop, cv2.MORPH_CLOSE, kernel)
        if margin > 0:
            crop = cv2.erode(crop, cv2.getStructuringElement(
                cv2.MORPH_ELLIPSE, (2 * margin + 1, 2 * margin + 1)))
        mask[y0:y1, x0:x1] = crop.view(bool)
        inner = bounding_box(crop)
        if inner is None:
            return mask, None
        x0, y0 = int(x0), int(y0)
        return mask, (x0 + inner[0], y0 + inner[1], x0 + inner[2], y0 + inner[3])
