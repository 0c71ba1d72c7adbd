#!/usr/bin/env python3
"""Self costs per instruction address from a callgrind file made with --dump-instr=yes.

    callgrind_per_address.py FILE [FUNCTION_SUBSTRING]

Prints one line per address of the functions whose name contains FUNCTION_SUBSTRING (every
function if omitted): the address in hex, then the file's events in its order (see its
`events:` line, e.g. Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw with --cache-sim=yes). Sort by a
column and look the addresses up in `objdump -d --no-show-raw-insn` to see which loads miss
(docs/benchmarks.md, "Embree rows, session 10"). Costs of calls (the line after `calls=`) are
the callee's, not the caller's, and are skipped.
"""
import collections
import re
import sys


def main() -> None:
    path = sys.argv[1]
    want = sys.argv[2] if len(sys.argv) > 2 else ''
    names: dict[str, str] = {}
    cost: dict[int, list[int]] = collections.defaultdict(list)
    current = ''
    addr = 0
    skip = False
    for line in open(path):
        line = line.rstrip('\n')
        if not line:
            continue
        m = re.match(r'^fn=\((\d+)\)(?: (.*))?$', line)
        if m:
            if m.group(2):
                names[m.group(1)] = m.group(2)
            current = names.get(m.group(1), '')
            continue
        m = re.match(r'^c(fn|fi|fl|ob)=\((\d+)\)(?: (.*))?$', line)
        if m:
            if m.group(1) == 'fn' and m.group(3):
                names[m.group(2)] = m.group(3)
            continue
        if line.startswith('calls='):
            skip = True
            continue
        if line[0] not in '0123456789+-*':
            continue
        tokens = line.split()
        first = tokens[0]
        if first.startswith('+'):
            addr += int(first[1:], 0)
        elif first.startswith('-'):
            addr -= int(first[1:], 0)
        elif first != '*':
            addr = int(first, 0)
        if skip:
            skip = False
            continue
        if want in current:
            events = [int(x) for x in tokens[2:]]  # tokens[1] is the line number (0 without -g)
            c = cost[addr]
            if len(c) < len(events):
                c.extend([0] * (len(events) - len(c)))
            for i, v in enumerate(events):
                c[i] += v
    for a in sorted(cost):
        print(f'{a:x} ' + ' '.join(str(v) for v in cost[a]))


if __name__ == '__main__':
    main()
