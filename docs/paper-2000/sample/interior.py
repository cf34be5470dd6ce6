# Number density of tube centres away from the walls (2 or 3 diameters), the bottom (1 or 2 diameters)
# and the top surface (below the 50 or 60 % quantile of the centres' heights), per m^3.
# Usage: python3 interior.py SAMPLE.json
import json, math, sys
s = json.load(open(sys.argv[1]))
b = s['state']['bodies']; n = s['tube']['n_circ'] * s['tube']['n_axial']; R = s['cell']['radius']
d = s['tube']['outer_diameter']
cs = []
for t in range(s['n_tubes']):
    ps = [b[t*n+k]['position'] for k in range(n)]
    cs.append([sum(p[i] for p in ps)/n for i in range(3)])
zs = sorted(c[2] for c in cs)
print('tubes', len(cs), 'cell R', R, 'top', s['cell']['top'], 'centre z quantiles 50/90/99', [round(zs[int(q*len(zs))],4) for q in (0.5,0.9,0.99)])
for (r_in, z_lo, z_hi) in [(R-2*d, 2*d, zs[int(0.6*len(zs))]), (R-3*d, 2*d, zs[int(0.5*len(zs))]), (R-2*d, 1*d, 4*d)]:
    if z_hi <= z_lo:
        print('interior r<%.3f z %.3f-%.3f: empty window (sample too small)' % (r_in, z_lo, z_hi))
        continue
    k = sum(1 for c in cs if math.hypot(c[0], c[1]) < r_in and z_lo < c[2] < z_hi)
    v = math.pi * r_in**2 * (z_hi - z_lo)
    print('interior r<%.3f z %.3f-%.3f: %d tubes, n = %.0f /m3' % (r_in, z_lo, z_hi, k, k / v))
print('n at the top', len(cs) / (math.pi * R * R * s['cell']['top']))
