"""The sagittal section's outlines and CoM at every wing angle, stacked over sections (docs/planar.md).

The wings turn about the hinge by theta_wing as one rigid body; the body rectangle stays put in
body coordinates. :class:`SectionOutlines` stacks G outlines with the same point count and gives
every point at T wing angles; :class:`SectionMasses` stacks K mass distributions per outline and
gives the whole robot's CoM. Both feed :mod:`selfright.models.convex_hull` and
:mod:`selfright.models.stable_states`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfright.geometry.shape import SagittalSection


@dataclass(frozen=True)
class SectionOutlines:
    """Outlines of G sections with the same point count, stacked (body (x, z) coordinates).

    Attributes
    ----------
    body : ndarray, shape (G, 4, 2)
        Body rectangles (m); the underside is ``body[:, 0]``-``body[:, 1]``.
    wing : ndarray, shape (G, n_w, 2)
        Wing outlines at theta_wing = 0 (m).
    hinge : ndarray, shape (G, 2)
        Hinges (m).
    scale : ndarray, shape (G,)
        The tolerances' length scale, the shell length L (m).
    """

    body: np.ndarray  # (G, 4, 2) m
    wing: np.ndarray  # (G, n_w, 2) m
    hinge: np.ndarray  # (G, 2) m
    scale: np.ndarray  # (G,) m, the tolerances' length scale (L)

    @staticmethod
    def stack(sections: list[SagittalSection]) -> SectionOutlines:
        """The outlines of ``sections``, stacked.

        Parameters
        ----------
        sections : list of SagittalSection
            G sections whose wings have the same number of outline points.
        """
        return SectionOutlines(
            body=np.stack([np.asarray(s.body, float) for s in sections]),
            wing=np.stack([np.asarray(s.wing, float) for s in sections]),
            hinge=np.stack([np.asarray(s.hinge, float) for s in sections]),
            scale=np.array([float(s.L) for s in sections]),
        )

    def take(self, rows: slice) -> SectionOutlines:
        """The outlines ``rows`` of the stack.

        Parameters
        ----------
        rows : slice
            Rows of the stack (geometries).
        """
        return SectionOutlines(
            body=self.body[rows],
            wing=self.wing[rows],
            hinge=self.hinge[rows],
            scale=self.scale[rows],
        )

    def points(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x and z of every point, body first, at each wing angle: shapes (G, T, 4 + n_w).

        Parameters
        ----------
        theta : ndarray, shape (T,)
            Wing angles (rad); the wing turns about the hinge (docs/planar.md).
        """
        c, s = np.cos(theta)[None, :, None], np.sin(theta)[None, :, None]
        hx, hz = self.hinge[:, 0, None, None], self.hinge[:, 1, None, None]
        rx = (self.wing[:, :, 0] - self.hinge[:, 0, None])[:, None, :]
        rz = (self.wing[:, :, 1] - self.hinge[:, 1, None])[:, None, :]
        G, T, n = len(self.hinge), len(theta), self.wing.shape[1]
        x, z = np.empty((G, T, 4 + n)), np.empty((G, T, 4 + n))
        x[:, :, :4], z[:, :, :4] = self.body[:, None, :, 0], self.body[:, None, :, 1]
        # In place, in the order of hx + rx c + rz s and hz - rx s + rz c.
        wx, wz, term = x[:, :, 4:], z[:, :, 4:], np.empty((G, T, n))
        np.multiply(rx, c, out=wx)
        np.add(hx, wx, out=wx)
        wx += np.multiply(rz, s, out=term)
        np.multiply(rx, s, out=wz)
        np.subtract(hz, wz, out=wz)
        wz += np.multiply(rz, c, out=term)
        return x, z


@dataclass(frozen=True)
class SectionMasses:
    """K mass distributions per geometry: body and wing CoMs (at theta_wing = 0) and masses.

    Attributes
    ----------
    com_body, com_wing : ndarray, shape (G, K, 2)
        CoMs of the body and of both wings together at theta_wing = 0 (m).
    m_body, m_wings : ndarray, shape (G, K)
        Body mass and the mass of both wings (kg).
    """

    com_body: np.ndarray  # (G, K, 2) m
    com_wing: np.ndarray  # (G, K, 2) m
    m_body: np.ndarray  # (G, K) kg
    m_wings: np.ndarray  # (G, K) kg

    @staticmethod
    def stack(sections: list[list[SagittalSection]]) -> SectionMasses:
        """The masses of ``sections[g][k]``, stacked.

        Parameters
        ----------
        sections : list of list of SagittalSection
            K sections for each of G geometries (their outlines are not read).
        """
        return SectionMasses(
            com_body=np.array([[np.asarray(s.com_body, float) for s in row] for row in sections]),
            com_wing=np.array([[np.asarray(s.com_wing, float) for s in row] for row in sections]),
            m_body=np.array([[float(s.m_body) for s in row] for row in sections]),
            m_wings=np.array([[float(s.m_wings) for s in row] for row in sections]),
        )

    def take(self, rows: slice) -> SectionMasses:
        """The mass distributions of the geometries ``rows``.

        Parameters
        ----------
        rows : slice
            Rows of the stack (geometries).
        """
        return SectionMasses(
            com_body=self.com_body[rows],
            com_wing=self.com_wing[rows],
            m_body=self.m_body[rows],
            m_wings=self.m_wings[rows],
        )

    def com(self, geom: SectionOutlines, theta: np.ndarray) -> np.ndarray:
        """Whole-robot CoM (m) at each wing angle, shape (G, K, T, 2).

        Parameters
        ----------
        geom : SectionOutlines
            The G outlines (their hinges are read).
        theta : ndarray, shape (T,)
            Wing angles (rad).
        """
        c, s = np.cos(theta)[None, None, :], np.sin(theta)[None, None, :]
        hx, hz = geom.hinge[:, None, None, 0], geom.hinge[:, None, None, 1]
        rx = (self.com_wing[..., 0] - geom.hinge[:, None, 0])[..., None]
        rz = (self.com_wing[..., 1] - geom.hinge[:, None, 1])[..., None]
        wx = hx + rx * c + rz * s
        wz = hz - rx * s + rz * c
        mb, mw = self.m_body[..., None], self.m_wings[..., None]
        m = mb + mw
        cx = (mb * self.com_body[..., 0, None] + mw * wx) / m
        cz = (mb * self.com_body[..., 1, None] + mw * wz) / m
        return np.stack([cx, cz], axis=-1)
