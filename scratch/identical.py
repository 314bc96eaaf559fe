"""Every non-amputee table trial against walk_table.json (exact equality of the result dicts)."""
import sys, json; sys.path.insert(0, 'paper/robustness')
import walk_table as w
ref = json.load(open('paper/robustness/walk_table.json'))
groups = sys.argv[1].split(',')
for g in groups:
    same = diff = 0
    for s in range(w.GROUPS[g]['seeds']):
        r = w.trial(g, s); k = f'{g}/{s}'
        if r == ref.get(k): same += 1
        else: diff += 1; print('DIFF', k, r, ref.get(k), flush=True)
    print(g, 'identical', same, 'different', diff, flush=True)
