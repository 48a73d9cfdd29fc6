#!/usr/bin/python3
"""Derives the momentum source of tests/carrier_mms.rs's manufactured solution with sympy and checks
the hand-written form used there.

Steady incompressible Navier-Stokes in pimpleFoam's laminar form (constant nu, divDevReff):
    S = div(u u) - div(nu (grad u + grad u^T - 2/3 tr(grad u) I)) + grad p
Manufactured solution on the periodic unit square (k = 2 pi): a Taylor-Green cell carried by a
uniform stream (a, b),
    u = a + sin(kx) cos(ky),  v = b - cos(kx) sin(ky),  p = cos(kx) cos(ky)/2
(not the Taylor-Green pressure, which would cancel the nonlinear term and vary at 2k).
Usage: scripts/mms-source.py   (prints S and the difference from the hand-derived form: 0 0)
"""
import sympy as sp

x, y, a, b, nu = sp.symbols("x y a b nu", real=True)
k = 2 * sp.pi
u = a + sp.sin(k * x) * sp.cos(k * y)
v = b - sp.cos(k * x) * sp.sin(k * y)
p = sp.cos(k * x) * sp.cos(k * y) / 2
U = [u, v]
X = [x, y]
div = sp.simplify(sum(sp.diff(U[i], X[i]) for i in range(2)))
assert div == 0, div
grad = [[sp.diff(U[j], X[i]) for j in range(2)] for i in range(2)]  # grad[i][j] = d U_j / d x_i
tr = grad[0][0] + grad[1][1]
S = []
for j in range(2):
    conv = sum(sp.diff(U[i] * U[j], X[i]) for i in range(2))
    visc = sum(
        sp.diff(nu * (grad[i][j] + grad[j][i] - sp.Rational(2, 3) * tr * (1 if i == j else 0)), X[i])
        for i in range(2)
    )
    S.append(sp.simplify(conv - visc + sp.diff(p, X[j])))
# The form written in tests/carrier_mms.rs.
hand = [
    a * k * sp.cos(k * x) * sp.cos(k * y)
    - b * k * sp.sin(k * x) * sp.sin(k * y)
    + 2 * nu * k**2 * sp.sin(k * x) * sp.cos(k * y)
    + k / 2 * sp.sin(2 * k * x)
    - k / 2 * sp.sin(k * x) * sp.cos(k * y),
    a * k * sp.sin(k * x) * sp.sin(k * y)
    - b * k * sp.cos(k * x) * sp.cos(k * y)
    - 2 * nu * k**2 * sp.cos(k * x) * sp.sin(k * y)
    + k / 2 * sp.sin(2 * k * y)
    - k / 2 * sp.cos(k * x) * sp.sin(k * y),
]
for j in range(2):
    print(f"S_{'xy'[j]} =", S[j])
print("difference from the hand-derived form:", *[sp.simplify(S[j] - hand[j]) for j in range(2)])
