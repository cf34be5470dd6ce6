# Plate stress against plate gap H: the seat at 0.05 m/s (main4, to step 406,209) beside the seat
# with the approach (main5), both from the same deposit. Columns of a seat row: OedometerRow with H
# in place of the strain.
import sys
from seatrows import seat_rows
_, slow = seat_rows('main4/checkpoint.cbor.zst')
_, fast = seat_rows(sys.argv[1] if len(sys.argv) > 1 else 'main5/checkpoint.cbor.zst')
H, S, SB, E, COORD, KE, V, STEP = 1, 2, 3, 5, 9, 12, 13, 15
def window(rows, h, dh=0.5e-3):
    sel = [r for r in rows if abs(r[H] - h) <= dh]
    if not sel: return None
    n = len(sel)
    return (n, sum(r[S] for r in sel)/n, max(r[S] for r in sel), sum(r[SB] for r in sel)/n,
            sum(r[COORD] for r in sel)/n, sum(r[KE] for r in sel)/n, sel[0][V], sel[0][STEP])
print('H_mm | slow: rows mean_top_Pa max_top_Pa mean_bottom_Pa coord KE_J | fast: same, v, step')
h = 0.1512
while h > 0.12:
    a, b = window(slow, h), window(fast, h)
    if a is None and b is None: break
    f = lambda w: 'none' if w is None else '%3d %7.1f %7.1f %7.1f %.3f %.2e' % w[:6]
    print('%.1f | %s | %s %s' % (h*1e3, f(a), f(b), '' if b is None else 'v=%g step=%d' % (b[6], b[7])))
    h -= 1e-3
