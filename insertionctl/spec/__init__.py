"""Task specifications: YAML task files, validated and resolved into SI `TaskSpec`s."""

from insertionctl.spec.errors import Problem, SpecError
from insertionctl.spec.loader import load_task, load_task_document
from insertionctl.spec.registry import list_tasks, resolve_task
from insertionctl.spec.task import TaskSpec

__all__ = ["Problem", "SpecError", "TaskSpec", "list_tasks", "load_task", "load_task_document", "resolve_task"]
