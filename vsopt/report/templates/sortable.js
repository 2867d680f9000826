// Click a heading of a table.sortable to sort by that column (numbers as numbers); again to reverse.
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("th").forEach(function (th, col) {
    th.addEventListener("click", function () {
      const body = table.tBodies[0], rows = Array.from(body.rows);
      const down = th.dataset.order !== "down";
      const key = function (r) { const t = r.cells[col].textContent, v = parseFloat(t); return isNaN(v) ? t : v; };
      rows.sort(function (a, b) {
        const x = key(a), y = key(b);
        return (x < y ? -1 : x > y ? 1 : 0) * (down ? -1 : 1);
      });
      th.dataset.order = down ? "down" : "up";
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
