"""Record score.py parse_recon on edge-case inputs (for tests/metrics_agreement.rs).

    python3 make_parse_cases.py SCORE_PY > parse_cases.json
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[1])))
import score  # noqa: E402

INPUTS = [
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,1],[0,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,0],[1,1],[0,0]]}], "x": 1}',
    '{"curves": [{"points": [[0,0],[1,0],[0,0]]}]}',
    '{"curves": [{"closed": 2, "points": [[0,0],[1,0],[0,0]]}]}',
    '{"curves": [{"closed": 0, "points": [[0,0],[1,0]]}]}',
    '{"curves": [{"closed": null, "points": [[0,0],[1,0]]}]}',
    '{"curves": [{"closed": "yes", "points": [[0,0],[1,0]]}]}',
    '{"curves": [{"closed": 1.0, "points": [[0,0],[1,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[0,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,0],[0,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,1],[1e-13,0]]}]}',
    '{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,1],[1e-11,0]]}]}',
    '{"curves": [{"points": [[0,0,5],[1,0,6]]}]}',
    '{"curves": [{"points": [["1.5","2"],[true,false]]}]}',
    '{"curves": [{"points": [[0,0],[1]]}]}',
    '{"curves": [{"points": [1, 2]}]}',
    '{"curves": [{"points": []}, {"points": [[]]}, {"points": [[3,4]]}]}',
    '{"curves": [{"points": "abc"}]}',
    '{"curves": [{"points": 5}]}',
    '{"curves": [{"points": null}]}',
    '{"curves": [{"points": [[0,null],[1,1]]}]}',
    '{"curves": [{"points": [[0,"x"],[1,1]]}]}',
    '{"curves": [{"points": [[[0,1]],[[1,1]]]}]}',
    '{"curves": [{"no": 1}]}',
    '{"curves": [5]}',
    '{"curves": 5}',
    '{"curve": []}',
    '{"curves": []}',
    '[[[0,0],[1,0],[1,1],[0,0]], [[0,0],[2,0]]]',
    '[[[0,0],[0,0],[0,0]]]',
    '[[[0,0],[1,0],[0,0]]]',
    '[{"points": [[0,0],[1,1]], "closed": false}]',
    '[]',
    '5',
    '"abc"',
    '{"curves": [{"points": [[NaN, 0], [1, 1]]}]}',
    '{"curves": [{"points": [[1e400, 0], [1, 1]]}]}',
    '{"curves": [',
    '',
    '   \n\t ',
    '# only a comment\n',
    '0 0\n1 0\n1 1\n0 0\n',
    '# c\n0 0\n1,0\n1 1\n0 0\n\n\n5 5\n6 6 extra\n',
    '0 0\r\n1 0\r\n\r\n2 2\r\n3 3\r\n',
    '0 0\r1 0\r\r2 2\r3 3',
    '0 0\x0c1 0\x0c\x0c2 2',
    '0\t0\n1\t0\n',
    '0 0\n0 0\n0 0\n',
    '0 0\nfoo\n',
    '0 0\n1\n',
    '1_0 2\n3 4\n',
    '0x10 1\n2 2\n',
    '1e400 0\n1 1\n',
    'inf 0\n1 1\n',
    '1.5e2 -2.5E-1\n+3 .5\n',
    '  # indented comment\n 1 2 \n 3 4 \n',
    '1 2\n  \n3 4\n',
    '1,2,3\n4,5,6\n',
]

out = []
for text in INPUTS:
    try:
        curves = score.parse_recon(text)
        out.append({"text": text, "ok": True,
                    "curves": [{"closed": bool(c), "points": P.tolist()} for P, c in curves]})
    except score.ReconError as e:
        out.append({"text": text, "ok": False, "error": str(e)})
print(json.dumps(out, indent=1))
