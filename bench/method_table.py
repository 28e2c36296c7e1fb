"""The per-scene table the sorter and compositor summaries share: every method's time and speed, fastest
first, its speed against a baseline method, and a column of its own."""


def print_method_table(scene, methods, base_name, last_label, last_value):
    """methods: name → benchmark row; last_value(row) gives the last column's text."""
    any_b = next(iter(methods.values()))
    print(f"## {scene}: {int(any_b['segments']):,} segments, longest list {int(any_b['longest_list'])}\n")
    print(f"| method | where | ms | M segments/s | × {base_name} | {last_label} |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    base = methods.get(base_name, {}).get("items_per_second")
    for m, b in sorted(methods.items(), key=lambda kv: -kv[1]["items_per_second"]):
        speed = b["items_per_second"]
        ratio = f"{speed / base:.1f}" if base else "–"
        where = "device" if b["device"] else "host"
        print(f"| {m} | {where} | {b['real_time']:.2f} | {speed / 1e6:.1f} | {ratio} | {last_value(b)} |")
    return base
