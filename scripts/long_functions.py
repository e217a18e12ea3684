#!/usr/bin/env python3
"""Functions over 80 lines outside tests, benches and examples: a line count from each `fn` line
to the closing brace at its indentation (crude, rustfmt-formatted code assumed).

    python3 scripts/long_functions.py     # from the repository root
"""
import re,sys,os
# crude: find 'fn name' at line start (after indentation), count lines until matching closing brace at same indentation
res=[]
for root,d,fs in os.walk('.'):
    if 'target' in root or '/.git' in root: continue
    for f in fs:
        if not f.endswith('.rs'): continue
        p=os.path.join(root,f)
        if '/tests/' in p or '/benches/' in p or '/examples/' in p: continue
        L=open(p).read().split('\n')
        intest=None
        for i,l in enumerate(L):
            if re.match(r'\s*#\[cfg\(test\)\]',l): 
                intest=len(l)-len(l.lstrip())
                # skip the rest once at mod level 0
                if intest==0: break
            m=re.match(r'(\s*)(pub(\([a-z]+\))? )?(const )?(async )?fn (\w+)',l)
            if m and not l.rstrip().endswith(';'):
                ind=m.group(1)
                for j in range(i+1,len(L)):
                    if L[j]==ind+'}':
                        n=j-i+1
                        if n>80: res.append((n,p,i+1,m.group(6)))
                        break
for r in sorted(res,reverse=True): print(*r)
