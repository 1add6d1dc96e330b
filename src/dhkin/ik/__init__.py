"""Inverse kinematics: closed form for the M-710iC/50 class, damped least squares for any arm."""

from dhkin.ik.analytic import BRANCH_NAMES, AnalyticIK, IKBatch, IKSolutions, flag_names

__all__ = ["BRANCH_NAMES", "AnalyticIK", "IKBatch", "IKSolutions", "flag_names"]
