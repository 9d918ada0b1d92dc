"""One page's language at run time: `Texts` translates and, when the language changes, re-translates every
label, hint, text, option and title the page made through a `TranslatedGui`, then calls the hooks of the
texts made on the fly (the status, a button that says Play or Pause). Why a GuiApi proxy: docs/design.md,
"Languages".
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from typing import Any

import viser
import viser.uplot

from app.page.language import DEFAULT, Language, language
from app.viser_internals import set_tab_label


class Texts:
    """A page's language, callable as its translator, and what it translated."""

    def __init__(self, lang: Language) -> None:
        self.language = lang
        self._made: list[tuple[Any, str, str]] = []  # (handle, attribute, message)
        self._choices: list[tuple[Any, tuple[str, ...]]] = []  # (dropdown or button group, its options' messages)
        self._charts: list[tuple[viser.GuiUplotHandle, str, tuple[str, ...], tuple[str, ...]]] = []  # title, labels
        self._tabs: list[tuple[viser.GuiTabHandle, str]] = []
        self._hooks: list[Callable[[], None]] = []
        self._lock = threading.Lock()

    def __call__(self, message: str) -> str:
        return self.language(message)

    @property
    def code(self) -> str:
        return self.language.code

    @staticmethod
    def of(gui: Any) -> Texts:
        """The Texts of a `TranslatedGui`; English (remembering nothing) for a plain GuiApi."""
        return gui.texts if isinstance(gui, TranslatedGui) else Texts(language(DEFAULT))

    def made(self, handle: Any, attribute: str, message: str | None) -> None:
        """Remember that ``handle.attribute`` shows ``message`` (only a catalog's message: the rest stays)."""
        if message and message in language(DEFAULT):
            with self._lock:
                self._made.append((handle, attribute, message))

    def on_switch(self, hook: Callable[[], None]) -> None:
        """Call ``hook`` after each switch of language (in the thread that switches: the loop's)."""
        with self._lock:
            self._hooks.append(hook)

    def source(self, text: str, messages: Iterable[str]) -> str | None:
        """The message among ``messages`` that ``text`` translates (None: none)."""
        return next((message for message in messages if self(message) == text), None)

    def options(self, handle: Any, messages: tuple[str, ...]) -> tuple[str, ...]:
        """Translate a dropdown's or button group's options (the messages among them), remembered."""
        with self._lock:
            self._choices.append((handle, messages))
        return tuple(map(self, messages))

    def chart(self, handle: viser.GuiUplotHandle, title: str, series: tuple[str, ...], axes: tuple[str, ...]) -> None:
        """Remember a chart's title and the messages of its series' and axes' labels."""
        with self._lock:
            self._charts.append((handle, title, series, axes))

    def tab(self, handle: viser.GuiTabHandle, message: str) -> None:
        with self._lock:
            self._tabs.append((handle, message))

    def switch(self, lang: Language) -> None:
        """Show the page in ``lang``: every text it made still as made in the new language, then the hooks."""
        with self._lock:
            old, self.language = self.language, lang
            made, choices, charts = list(self._made), list(self._choices), list(self._charts)
            tabs, hooks = list(self._tabs), list(self._hooks)
        if old is lang:
            return
        for handle, attribute, message in made:
            if getattr(handle, attribute) == old(message):  # else the page changed it since: a hook says it anew
                setattr(handle, attribute, lang(message))
        for handle, messages in choices:
            chosen = next((m for m in messages if old(m) == handle.value), None)
            handle.options = tuple(map(lang, messages))
            if chosen is not None:
                handle.value = lang(chosen)
        for chart, title, series, axes in charts:
            chart.series = tuple({**s, "label": lang(label)} for s, label in zip(chart.series, series))
            chart.axes = tuple({**a, "label": lang(label)} for a, label in zip(chart.axes, axes))
            chart.title = lang(title)
        for handle, message in tabs:
            set_tab_label(handle, lang(message))
        for hook in hooks:
            hook()


class TranslatedGui:
    """A viser GuiApi whose new elements' labels, hints, texts, options and titles are translated by
    ``texts`` (and re-translated when its language changes); everything else is the GuiApi's own."""

    def __init__(self, gui: viser.GuiApi, texts: Texts) -> None:
        self._gui, self.texts = gui, texts

    def __getattr__(self, name: str) -> Any:
        return getattr(self._gui, name)

    def _add(self, method: str, text: str, *args: Any, attribute: str = "label", **kwargs: Any) -> Any:
        t, hint = self.texts, kwargs.get("hint")
        if hint:
            kwargs["hint"] = t(hint)
        handle = getattr(self._gui, method)(t(text), *args, **kwargs)
        t.made(handle, attribute, text)
        t.made(handle, "hint", hint)
        return handle

    def add_folder(self, label: str, *args: Any, **kwargs: Any) -> viser.GuiFolderHandle:
        return self._add("add_folder", label, *args, **kwargs)

    def add_button(self, label: str, *args: Any, **kwargs: Any) -> viser.GuiButtonHandle:
        return self._add("add_button", label, *args, **kwargs)

    def add_checkbox(self, label: str, *args: Any, **kwargs: Any) -> viser.GuiCheckboxHandle:
        return self._add("add_checkbox", label, *args, **kwargs)

    def add_slider(self, label: str, *args: Any, **kwargs: Any) -> viser.GuiSliderHandle:
        return self._add("add_slider", label, *args, **kwargs)

    def add_text(self, label: str, *args: Any, **kwargs: Any) -> viser.GuiTextHandle:
        return self._add("add_text", label, *args, **kwargs)

    def add_command(self, label: str, *args: Any, **kwargs: Any) -> viser.CommandHandle:
        return self._add("add_command", label, *args, **kwargs)

    def add_markdown(self, content: str, *args: Any, **kwargs: Any) -> viser.GuiMarkdownHandle:
        return self._add("add_markdown", content, *args, attribute="content", **kwargs)

    def add_html(self, content: str, *args: Any, **kwargs: Any) -> viser.GuiHtmlHandle:
        return self._add("add_html", content, *args, attribute="content", **kwargs)

    def add_dropdown(self, label: str, options: Iterable[str], *args: Any, **kwargs: Any) -> viser.GuiDropdownHandle:
        return self._choices("add_dropdown", label, tuple(options), *args, **kwargs)

    def add_button_group(self, label: str, options: Iterable[str], *args: Any, **kwargs: Any) -> Any:
        return self._choices("add_button_group", label, tuple(options), *args, **kwargs)

    def _choices(self, method: str, label: str, options: tuple[str, ...], *args: Any, **kwargs: Any) -> Any:
        """A dropdown or button group: options that are messages are translated (the others are names)."""
        messages = any(option in language(DEFAULT) for option in options)
        if messages and kwargs.get("initial_value") is not None:
            kwargs["initial_value"] = self.texts(kwargs["initial_value"])
        handle = self._add(method, label, tuple(map(self.texts, options)) if messages else options, *args, **kwargs)
        if messages:
            self.texts.options(handle, options)
        return handle

    def add_uplot(self, *args: Any, series: tuple, title: str | None = None, axes: tuple = (), **kwargs: Any) -> Any:
        t = self.texts
        labels = tuple(s.get("label", "") for s in series)
        axis_labels = tuple(a.get("label", "") for a in axes)
        handle = self._gui.add_uplot(
            *args,
            series=tuple(viser.uplot.Series(**{**s, "label": t(label)}) for s, label in zip(series, labels)),
            title=t(title) if title else title,
            axes=tuple(viser.uplot.Axis(**{**a, "label": t(label)}) for a, label in zip(axes, axis_labels)),
            **kwargs,
        )
        t.chart(handle, title or "", labels, axis_labels)
        return handle

    def add_panel(self, *args: Any, **kwargs: Any) -> TranslatedPanel:
        return TranslatedPanel(self._gui.add_panel(*args, **kwargs), self.texts)


class TranslatedPanel:
    """A viser panel whose tabs' labels are translated by ``texts``."""

    def __init__(self, panel: viser.PanelHandle, texts: Texts) -> None:
        self._panel, self._texts = panel, texts

    def __getattr__(self, name: str) -> Any:
        return getattr(self._panel, name)

    def add_tab(self, label: str, icon: Any = None) -> viser.GuiTabHandle:
        tab = self._panel.add_tab(self._texts(label), icon)
        self._texts.tab(tab, label)
        return tab
