"""What people read: tables, figures, the HTML report, and a user's runs compared with the published ones."""
