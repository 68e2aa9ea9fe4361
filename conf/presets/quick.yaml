# Quick preset: tiny sizes so the end-to-end flow finishes in minutes on 2 cores.
run: {seed: 0}
retarget: {ablation: {seconds: 1.5}}
