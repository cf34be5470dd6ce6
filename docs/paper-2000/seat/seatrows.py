# Reads the seat rows buffered in an oedometer checkpoint (bits of f64, H in place of the strain).
import sys, struct, cbor2, zstandard, csv, io
def seat_rows(path):
    with open(path,'rb') as f:
        data = zstandard.ZstdDecompressor().stream_reader(f).read()
    cp = cbor2.loads(data)
    prog = cp['progress']
    cols = None
    rows = [[struct.unpack('<d', struct.pack('<Q', b))[0] for b in r] for r in prog['seat_rows']]
    return cp, rows
if __name__ == '__main__':
    cp, rows = seat_rows(sys.argv[1])
    print(len(rows), 'seat rows; phase', cp['progress']['phase'], 'approach_over', cp['progress'].get('approach_over'))
    print(rows[-1])
