"""Figures of recordings: paper-style plots of one run or two overlaid (``biped-teleop plot``)."""
