"""The lines every benchmark summary opens with: what ran, where, and how loaded the machine was."""


def context_lines(ctx, device=False):
    """From the context our benchmark main adds (bench/benchmark_main.cpp): device, cpu, git, date, load."""
    lines = [f"- device: {ctx.get('vulkan_device')}"] if device else []
    return lines + [f"- cpu: {ctx.get('cpu')} × {ctx.get('num_cpus')}", f"- git: {ctx.get('git_commit')}",
                    f"- date: {ctx.get('date')}", f"- load average at start: {ctx.get('load_average_at_start')}"]


def single_thread_lines(ctx):
    """From Google Benchmark's own context, for the one-thread kernel benchmarks."""
    return [f"- cpu: {ctx.get('host_name')}, {ctx.get('num_cpus')} × {ctx.get('mhz_per_cpu')} MHz, one thread",
            f"- date: {ctx.get('date')}", f"- load average at start: {ctx.get('load_avg')}"]


def print_header(title, lines):
    print(f"# {title}\n")
    print("\n".join(lines))
