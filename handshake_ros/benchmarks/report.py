"""How the measuring tools (tools/*.py) end: the figures with the machine they were
measured on (its load says how far to trust a latency), printed and optionally saved."""
import json
import os
from pathlib import Path


def write_report(result, json_path=None):
    """Add `machine` to `result`, print it as JSON, and write it to `json_path` if given."""
    result['machine'] = {'cpus': os.cpu_count(), 'load_1min': round(os.getloadavg()[0], 2)}
    text = json.dumps(result, indent=1)
    print(text)
    if json_path:
        Path(json_path).write_text(text + '\n')
