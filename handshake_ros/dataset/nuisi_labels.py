"""The action labels of the NuiSI dataset (dataset/nuisi.py), apart from its reader so that
the command line lists them without loading it."""

NUISI_LABELS = {0: 'waving', 1: 'handshake', 2: 'rocket', 3: 'parachute'}
HANDSHAKE_LABEL = 1


def parse_labels(values):
    """NuiSI label ids from names or numbers ('handshake', '2', ...)."""
    by_name = {name: label for label, name in NUISI_LABELS.items()}
    labels = []
    for value in values:
        text = str(value).strip().lower()
        if text in by_name:
            labels.append(by_name[text])
        elif text.isdigit() and int(text) in NUISI_LABELS:
            labels.append(int(text))
        else:
            raise ValueError(f'unknown NuiSI label {value!r}: use one of '
                             f'{", ".join(f"{k} ({v})" for k, v in NUISI_LABELS.items())}')
    return sorted(set(labels))
