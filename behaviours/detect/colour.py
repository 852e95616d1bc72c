"""Colour-segmentation detector: HSV thresholds, morphology, connected blobs, depth sphere fit.

Per blob: the pixels of one colour class (ripe or unripe, from HSV ranges per crop) are cleaned by
morphological opening and closing and split into connected components; tiny blobs are dropped.

* A whole fruit (a round blob): its centre is on the ray through the blob's centroid, one radius
  (from the blob's size and depth) behind the median depth of its central half: the centroid is
  sub-pixel and the median averages the depth noise of many pixels.
* A partly hidden fruit (a blob cut by a leaf or the image border): its pixels are back-projected
  with the depth image and the intrinsics, and a sphere is fitted to those surface points
  (``fit_sphere``): its centre is the fruit's centre although only a cap of it is visible. When the
  fit is implausible (a radius outside the crop's range, e.g. a nearly flat sliver), the centre is
  put one estimated radius behind the blob's median surface point, along the viewing ray.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from harvest_bt.behaviours.detect.detection import Detection, DetectorBackend, camera_points, fit_sphere
from harvest_bt.robots.interfaces.camera import Frame

HsvRange = tuple[int, int, int, int, int, int]  # h_lo, s_lo, v_lo, h_hi, s_hi, v_hi (OpenCV: H 0-179)


@dataclass(frozen=True)
class ColourSettings:
    """Thresholds of one crop: HSV ranges per label, blob size and plausible fruit radii."""

    ripe: tuple[HsvRange, ...]
    unripe: tuple[HsvRange, ...]
    radius_m: tuple[float, float]
    min_area_px: int = 12
    kernel_px: int = 3
    max_depth_m: float = 2.5


# Red wraps around hue 0, hence two ranges. Unripe strawberries are pale yellow-green: lower
# saturation than leaves and stems, which are darker and more saturated greens.
PRESETS: dict[str, ColourSettings] = {
    "strawberry": ColourSettings(
        ripe=((0, 120, 60, 8, 255, 255), (170, 120, 60, 179, 255, 255)),
        unripe=((22, 40, 140, 50, 130, 255),),
        radius_m=(0.008, 0.03),
    ),
    # Apples: ripe red (same hues as a ripe strawberry); unripe yellow-green, brighter than the
    # darker, more saturated green of leaves; 72-85 mm across.
    "apple": ColourSettings(
        ripe=((0, 120, 60, 8, 255, 255), (170, 120, 60, 179, 255, 255)),
        unripe=((28, 90, 130, 50, 255, 255),),
        radius_m=(0.025, 0.055),
        min_area_px=30,
    ),
    # Sweet peppers: ripe red; unripe a saturated green (S above 190) where the plant's leaves,
    # stems and peduncles are duller greens (S at most about 160); 70-90 mm bell peppers.
    "sweet_pepper": ColourSettings(
        ripe=((0, 120, 60, 8, 255, 255), (170, 120, 60, 179, 255, 255)),
        unripe=((38, 190, 90, 68, 255, 255),),
        radius_m=(0.025, 0.065),
        min_area_px=30,
    ),
}


class ColourDetector(DetectorBackend):
    """Finds fruit by colour in RGB and locates it in 3-D with depth."""

    def __init__(self, settings: ColourSettings) -> None:
        self.settings = settings
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (settings.kernel_px, settings.kernel_px))

    def detect(self, frame: Frame) -> list[Detection]:
        hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
        near = frame.depth < self.settings.max_depth_m
        found = []
        for label, ranges in (("ripe", self.settings.ripe), ("unripe", self.settings.unripe)):
            mask = self._mask(hsv, ranges) & near
            found += self._blobs(frame, mask, label)
        return found

    def _mask(self, hsv: np.ndarray, ranges: tuple[HsvRange, ...]) -> np.ndarray:
        mask = np.zeros(hsv.shape[:2], dtype=np.uint8)
        for h_lo, s_lo, v_lo, h_hi, s_hi, v_hi in ranges:
            mask |= cv2.inRange(hsv, (h_lo, s_lo, v_lo), (h_hi, s_hi, v_hi))
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._kernel)
        return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._kernel) > 0

    def _blobs(self, frame: Frame, mask: np.ndarray, label: str) -> list[Detection]:
        count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
        out = []
        for index in range(1, count):
            area = int(stats[index, cv2.CC_STAT_AREA])
            if area < self.settings.min_area_px:
                continue
            rows, cols = np.nonzero(labels == index)
            located = self._locate(frame, rows, cols, centroids[index])
            if located is None:
                continue
            centre, radius = located
            u, v = centroids[index]
            out.append(Detection(label, tuple(float(c) for c in centre), radius, (float(u), float(v)), area))
        return out

    def _locate(self, frame: Frame, rows: np.ndarray, cols: np.ndarray,
                centroid: np.ndarray) -> tuple[np.ndarray, float] | None:
        lo, hi = self.settings.radius_m
        if _round(rows, cols):
            centre_cam, radius = self._from_silhouette(frame, rows, cols, centroid)
        else:
            points = camera_points(frame, rows, cols)
            fit = fit_sphere(points)
            if fit is not None and lo <= fit[1] <= hi:
                centre_cam, radius = fit
            else:
                centre_cam, radius = self._behind_surface(frame, points, len(rows))
        if not lo <= radius <= hi:
            return None
        world = frame.pose @ np.append(centre_cam, 1.0)
        return world[:3], radius

    @staticmethod
    def _from_silhouette(frame: Frame, rows: np.ndarray, cols: np.ndarray,
                         centroid: np.ndarray) -> tuple[np.ndarray, float]:
        """A whole fruit: its centre lies on the ray through the blob's centroid (sub-pixel, so a
        fraction of a millimetre across the view), one radius behind the front surface, whose depth
        is the median over the blob's central half (depth noise averages out over many pixels)."""
        k = frame.intrinsics
        u, v = float(centroid[0]), float(centroid[1])
        radius_px = float(np.sqrt(len(rows) / np.pi))
        central = (cols - u) ** 2 + (rows - v) ** 2 <= (0.5 * radius_px) ** 2
        z_front = float(np.median(frame.depth[rows[central], cols[central]]))
        ray = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
        radius = radius_px * z_front / k.fx
        front = ray * z_front
        return front + radius * ray / np.linalg.norm(ray), radius

    @staticmethod
    def _behind_surface(frame: Frame, points: np.ndarray, area: int) -> tuple[np.ndarray, float]:
        surface = np.median(points, axis=0)
        radius = float(np.sqrt(area / np.pi) * surface[2] / frame.intrinsics.fx)
        return surface + radius * surface / np.linalg.norm(surface), radius


def _round(rows: np.ndarray, cols: np.ndarray) -> bool:
    """Does the blob look like a whole disc (not cut by a leaf or the image border)? Its area is
    then close to that of the circle through its farthest pixels."""
    points = np.column_stack((cols, rows)).astype(np.float32)
    _, enclosing = cv2.minEnclosingCircle(points)
    return len(rows) >= 0.75 * np.pi * (enclosing + 0.5) ** 2
